"""E57 point clouds (ASTM E2807, the exchange format of terrestrial laser scanners) via pye57.

An E57 file holds one or more scans (``/data3D``), each in its own frame with a pose (a unit
quaternion and a translation) into the file's frame: a floor scanned from ten stations is ten
scans. :func:`read_e57` reads every scan, moves it into the file's frame and concatenates them
in file order, so the result is the registered cloud the scanner software exported.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import PointCloudFormatError

CARTESIAN = ('cartesianX', 'cartesianY', 'cartesianZ')
SPHERICAL = ('sphericalRange', 'sphericalAzimuth', 'sphericalElevation')
SIGNATURE = b'ASTM-E57'
"""The first 8 bytes of every E57 file (ASTM E2807, 8.2)."""


def read_e57(path: str | Path) -> np.ndarray:
    """Read the points of every scan of an E57 file, in the file's frame.

    Parameters
    ----------
    path : str or Path
        A ``.e57`` file; its scans in cartesian or spherical coordinates.

    Returns
    -------
    points : (N, 3) float64 ndarray [m]
        The scans in file order, each point ``R p + t`` with its scan's pose (``R`` from the
        quaternion w, x, y, z; identity when the scan has no pose). A point whose
        ``cartesianInvalidState`` / ``sphericalInvalidState`` is not 0 (no return, or a
        direction without a range) is NaN, so the points keep the file's order and count.

    Raises
    ------
    PointCloudFormatError
        Not an E57 file (no signature), a file libE57 cannot read (truncated, a page checksum
        that does not match), or a scan with neither the three cartesian nor the three
        spherical coordinates.
    """
    try:
        import pye57
        from pye57 import libe57
    except ImportError as exc:                      # e.g. a platform without its wheels
        raise PointCloudFormatError(f'{path}: reading E57 needs the pye57 package (pip install'
                                    f' pye57): {exc}') from None
    with open(path, 'rb') as head:
        if head.read(len(SIGNATURE)) != SIGNATURE:
            raise PointCloudFormatError(f'{path}: not an E57 file (it does not start with '
                                        f'the signature {SIGNATURE.decode()})')
    try:
        with pye57.E57(str(path)) as e57:
            scans = [_read_scan(e57, k) for k in range(e57.scan_count)]
    except libe57.E57Exception as exc:
        detail = str(exc).strip().splitlines()[0] if str(exc).strip() else 'E57Exception'
        raise PointCloudFormatError(f'{path}: unreadable E57 file: {detail}') from None
    if not scans:
        return np.zeros((0, 3))
    return np.concatenate(scans)


def _read_scan(e57, index: int) -> np.ndarray:
    """(M, 3) float64 points of scan ``index`` in the file's frame (invalid points NaN)."""
    header = e57.get_header(index)
    fields = set(header.point_fields)
    if set(CARTESIAN) <= fields:
        names, state = CARTESIAN, 'cartesianInvalidState'
    elif set(SPHERICAL) <= fields:
        names, state = SPHERICAL, 'sphericalInvalidState'
    else:
        raise PointCloudFormatError(
            f'{e57.path}: scan {index} has neither cartesianX/Y/Z nor sphericalRange/Azimuth/'
            f'Elevation (its fields: {", ".join(sorted(fields)) or "none"})')
    wanted = list(names) + ([state] if state in fields else [])
    data, buffers = e57.make_buffers(wanted, header.point_count)
    if header.point_count:
        header.points.reader(buffers).read()
    a, b, c = (np.asarray(data[n], dtype=np.float64) for n in names)
    if names is SPHERICAL:
        xyz = spherical_to_cartesian(a, b, c)
    else:
        xyz = np.column_stack([a, b, c])
    if state in data:
        xyz[np.asarray(data[state]) != 0] = np.nan
    if header.has_pose():
        xyz = xyz @ quaternion_matrix(header.rotation).T + np.asarray(header.translation)
    return xyz


def spherical_to_cartesian(rng: np.ndarray, azimuth: np.ndarray,
                           elevation: np.ndarray) -> np.ndarray:
    """E57 spherical coordinates to cartesian (ASTM E2807, 8.4.12).

    Parameters
    ----------
    rng : (M,) float [m]
    azimuth : (M,) float [rad]
        From +x towards +y.
    elevation : (M,) float [rad]
        From the xy plane towards +z.

    Returns
    -------
    (M, 3) float64 ndarray [m]
    """
    flat = rng * np.cos(elevation)
    return np.column_stack([flat * np.cos(azimuth), flat * np.sin(azimuth),
                            rng * np.sin(elevation)])


def quaternion_matrix(q: np.ndarray) -> np.ndarray:
    """The (3, 3) rotation of the quaternion ``q`` = (w, x, y, z), normalised first.

    Raises
    ------
    ValueError
        A zero or non-finite quaternion.
    """
    q = np.asarray(q, dtype=np.float64)
    norm = float(np.linalg.norm(q))
    if not (np.isfinite(norm) and norm > 0):
        raise ValueError(f'scan pose rotation {q.tolist()} is not a rotation quaternion')
    w, x, y, z = q / norm
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
