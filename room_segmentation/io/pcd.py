"""PCD point clouds (Point Cloud Library format, v0.7): ascii, binary and binary_compressed.

ascii and binary are parsed here; binary_compressed (LZF, column-major) is delegated to open3d.
Only the ``x``, ``y``, ``z`` fields are read; NaN points of organised clouds are kept.
See https://pointclouds.org/documentation/tutorials/pcd_file_format.html.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import PointCloudFormatError

_TYPES = {('F', 4): 'f4', ('F', 8): 'f8', ('I', 1): 'i1', ('I', 2): 'i2', ('I', 4): 'i4',
          ('I', 8): 'i8', ('U', 1): 'u1', ('U', 2): 'u2', ('U', 4): 'u4', ('U', 8): 'u8'}
_DATA = ('ascii', 'binary', 'binary_compressed')
_MAX_HEADER_LINES = 64


@dataclass
class PcdHeader:
    """A parsed PCD header.

    Attributes
    ----------
    fields : list of str
    dtypes : list of str
        numpy type code (little-endian) per field.
    counts : list of int
        Elements per field.
    n_points : int
    data : str
        'ascii', 'binary' or 'binary_compressed'.
    n_bytes : int
        Size of the header in bytes.
    """

    fields: list[str]
    dtypes: list[str]
    counts: list[int]
    n_points: int
    data: str
    n_bytes: int

    def row_dtype(self) -> np.dtype:
        """Structured dtype of one binary point."""
        return np.dtype([(name, '<' + code, (count,)) if count > 1 else (name, '<' + code)
                         for name, code, count in zip(self.fields, self.dtypes, self.counts)])

    def ascii_columns(self) -> tuple[int, int, int]:
        """Text column of ``x``, ``y`` and ``z`` (fields with COUNT > 1 span several columns)."""
        starts = np.concatenate([[0], np.cumsum(self.counts)[:-1]])
        return tuple(int(starts[self.fields.index(axis)]) for axis in 'xyz')


def _fail(path: Path, message: str) -> PointCloudFormatError:
    return PointCloudFormatError(f'{path}: not a valid PCD file: {message}')


def _integers(path: Path, key: str, values: list[str]) -> list[int]:
    try:
        numbers = [int(v) for v in values]
    except ValueError:
        raise _fail(path, f'{key} must hold integers, got {" ".join(values)!r}') from None
    if any(n < 0 for n in numbers):
        raise _fail(path, f'{key} must not be negative')
    return numbers


def _read_header_lines(path: Path, stream) -> tuple[dict[str, list[str]], int]:
    entries: dict[str, list[str]] = {}
    n_bytes = 0
    for _ in range(_MAX_HEADER_LINES):
        raw = stream.readline(4096)
        if not raw:
            break
        n_bytes += len(raw)
        words = raw.decode('ascii', errors='replace').split('#', 1)[0].split()
        if not words:
            continue
        entries[words[0].upper()] = words[1:]
        if words[0].upper() == 'DATA':
            return entries, n_bytes
    raise _fail(path, 'the header has no DATA line')


def read_pcd_header(path: Path, stream) -> PcdHeader:
    """Parse the header of a PCD file from binary ``stream`` (left at the first data byte).

    Raises
    ------
    PointCloudFormatError
        When a required entry is missing or inconsistent.
    """
    entries, n_bytes = _read_header_lines(path, stream)
    for key in ('FIELDS', 'SIZE', 'TYPE'):
        if key not in entries:
            raise _fail(path, f'the header has no {key} line')
    fields = entries['FIELDS']
    sizes = _integers(path, 'SIZE', entries['SIZE'])
    counts = _integers(path, 'COUNT', entries.get('COUNT', ['1'] * len(fields)))
    types = [t.upper() for t in entries['TYPE']]
    if not (len(fields) == len(sizes) == len(types) == len(counts)):
        raise _fail(path, 'FIELDS, SIZE, TYPE and COUNT have different lengths')
    missing = [axis for axis in 'xyz' if axis not in fields]
    if missing:
        raise _fail(path, f'it has no {"/".join(missing)} field')
    dtypes = []
    for name, kind, size in zip(fields, types, sizes):
        if (kind, size) not in _TYPES:
            raise _fail(path, f'field {name!r} has unsupported TYPE {kind} SIZE {size}')
        dtypes.append(_TYPES[kind, size])
    data = entries['DATA'][0].lower() if entries['DATA'] else ''
    if data not in _DATA:
        raise _fail(path, f'unsupported DATA {data!r} (expected one of {", ".join(_DATA)})')
    return PcdHeader(fields, dtypes, counts, _point_count(path, entries), data, n_bytes)


def _point_count(path: Path, entries: dict[str, list[str]]) -> int:
    if 'POINTS' in entries:
        (n,) = _integers(path, 'POINTS', entries['POINTS'][:1] or ['x'])
        return n
    if 'WIDTH' in entries and 'HEIGHT' in entries:
        (width,) = _integers(path, 'WIDTH', entries['WIDTH'][:1] or ['x'])
        (height,) = _integers(path, 'HEIGHT', entries['HEIGHT'][:1] or ['x'])
        return width * height
    raise _fail(path, 'the header has neither POINTS nor WIDTH/HEIGHT')


def _read_binary(path: Path, stream, header: PcdHeader) -> np.ndarray:
    dtype = header.row_dtype()
    expected = header.n_points * dtype.itemsize
    data = stream.read(expected)
    if len(data) < expected:
        raise _fail(path, f'truncated: {header.n_points} points need {expected} bytes of data, '
                          f'found {len(data)}')
    rows = np.frombuffer(data, dtype=dtype, count=header.n_points)
    return np.column_stack([rows[axis].astype(np.float64) for axis in 'xyz'])


def _read_ascii(path: Path, header: PcdHeader) -> np.ndarray:
    if header.n_points == 0:
        return np.empty((0, 3))
    with open(path, 'rb') as stream:
        stream.seek(header.n_bytes)
        text = stream.read().decode('ascii', errors='replace')
    try:
        rows = np.loadtxt(text.splitlines(), dtype=np.float64, usecols=header.ascii_columns(),
                          max_rows=header.n_points, ndmin=2)
    except ValueError as exc:
        detail = str(exc).splitlines()[0] if str(exc) else 'ValueError'
        raise _fail(path, f'bad point data ({detail})') from None
    if len(rows) < header.n_points:
        raise _fail(path, f'truncated: the header announces {header.n_points} points, '
                          f'found {len(rows)}')
    return rows


def _check_compressed(path: Path, stream, header: PcdHeader) -> None:
    """Check the two uint32 sizes that open a binary_compressed body before decoding.

    open3d does not validate them and can return garbage for a corrupt file.
    """
    sizes = stream.read(8)
    if len(sizes) < 8:
        raise _fail(path, 'corrupt binary_compressed data: no size fields')
    compressed, uncompressed = np.frombuffer(sizes, dtype='<u4').tolist()
    expected = header.n_points * header.row_dtype().itemsize
    unpadded = header.n_points * sum(  # PCL drops '_' padding fields when compressing
        np.dtype(code).itemsize * count
        for name, code, count in zip(header.fields, header.dtypes, header.counts) if name != '_')
    available = len(stream.read(compressed + 1))
    if uncompressed not in (expected, unpadded) or compressed == 0 or available < compressed:
        raise _fail(path, f'corrupt binary_compressed data: {uncompressed} bytes announced '
                          f'for {expected}, {compressed} compressed bytes announced, '
                          f'{available} present')


def _read_compressed(path: Path, header: PcdHeader) -> np.ndarray:
    import open3d as o3d

    with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
        cloud = o3d.io.read_point_cloud(str(path), format='pcd', remove_nan_points=False,
                                        remove_infinite_points=False)
    points = np.asarray(cloud.points, dtype=np.float64)
    if len(points) != header.n_points:
        raise _fail(path, f'the compressed data could not be decoded (header announces '
                          f'{header.n_points} points, decoded {len(points)})')
    return points


def read_pcd(path: str | Path) -> np.ndarray:
    """Read the ``x``, ``y``, ``z`` fields of a PCD file.

    Parameters
    ----------
    path : str or Path
        A PCD v0.7 file with DATA ascii, binary or binary_compressed.

    Returns
    -------
    points : (N, 3) float64 ndarray [file units, normally m]
        In file order; NaN points are kept.

    Raises
    ------
    PointCloudFormatError
        When the header or the data is malformed or truncated.
    """
    path = Path(path)
    with open(path, 'rb') as stream:
        header = read_pcd_header(path, stream)
        if header.data == 'binary':
            return _read_binary(path, stream, header)
        if header.data == 'binary_compressed':
            if header.n_points == 0:
                return np.empty((0, 3))
            _check_compressed(path, stream, header)
    if header.data == 'ascii':
        return _read_ascii(path, header)
    return _read_compressed(path, header)
