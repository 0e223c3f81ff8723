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
CHUNK = 1 << 20
"""Points read per call of libE57's reader (its buffers: 1 M points x the fields)."""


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
            headers = [e57.get_header(k) for k in range(e57.scan_count)]
            counts = [int(h.point_count) for h in headers]
            points = np.empty((sum(counts), 3))     # filled scan by scan: no concatenation
            start = 0
            for k, (header, n) in enumerate(zip(headers, counts)):
                _read_scan(e57, k, header, points[start:start + n])
                start += n
    except libe57.E57Exception as exc:
        detail = str(exc).strip().splitlines()[0] if str(exc).strip() else 'E57Exception'
        raise PointCloudFormatError(f'{path}: unreadable E57 file: {detail}') from None
    return points


def _read_scan(e57, index: int, header, out: np.ndarray) -> None:
    """Scan ``index`` into ``out`` : (M, 3) float64 [m], in the file's frame (invalid: NaN).

    Its coordinates are read in chunks of ``CHUNK`` points, so the scan needs no more than
    ``out`` and one chunk of buffers.
    """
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
    n = len(out)
    if n == 0:
        return
    pose = ((quaternion_matrix(header.rotation), np.asarray(header.translation, np.float64))
            if header.has_pose() else None)
    data, buffers = e57.make_buffers(wanted, min(n, CHUNK))
    reader = header.points.reader(buffers)
    try:
        start = 0
        while start < n:
            got = int(reader.read())
            if got <= 0:
                raise PointCloudFormatError(f'{e57.path}: scan {index} ends after {start} of'
                                            f' its {n} points')
            part = out[start:start + got]
            a, b, c = (np.asarray(data[name][:got], dtype=np.float64) for name in names)
            part[:] = (spherical_to_cartesian(a, b, c) if names is SPHERICAL
                       else np.column_stack([a, b, c]))
            if state in data:
                part[np.asarray(data[state][:got]) != 0] = np.nan
            if pose is not None:
                part[:] = part @ pose[0].T + pose[1]
            start += got
    finally:
        reader.close()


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
