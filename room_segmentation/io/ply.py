"""PLY point clouds: a reader for ascii and binary (little/big endian) and labelled writers.

Only the ``vertex`` element's ``x``, ``y``, ``z`` properties are read; they may have any numeric
PLY type and every other property or element is skipped.  See
http://paulbourke.net/dataformats/ply/ for the format.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

import numpy as np

from .atomic import atomic_path
from .errors import PointCloudFormatError

PLY_TYPES = {
    'char': 'i1', 'int8': 'i1', 'uchar': 'u1', 'uint8': 'u1',
    'short': 'i2', 'int16': 'i2', 'ushort': 'u2', 'uint16': 'u2',
    'int': 'i4', 'int32': 'i4', 'uint': 'u4', 'uint32': 'u4',
    'float': 'f4', 'float32': 'f4', 'double': 'f8', 'float64': 'f8',
}
"""PLY scalar type name -> numpy type code (without byte order)."""

_FORMATS = {'ascii': '', 'binary_little_endian': '<', 'binary_big_endian': '>'}
_MAX_HEADER_BYTES = 1 << 20


@dataclass
class PlyElement:
    """One ``element`` of a PLY header: its name, row count and ``(name, type or None)``.

    A property whose type is ``None`` is a list property (variable length).
    """

    name: str
    count: int
    properties: list[tuple[str, str | None]]

    @property
    def has_lists(self) -> bool:
        return any(kind is None for _, kind in self.properties)

    def dtype(self, byte_order: str) -> np.dtype:
        """Structured dtype of one binary row (only valid without list properties)."""
        return np.dtype([(name, byte_order + PLY_TYPES[kind]) for name, kind in self.properties])


@dataclass
class PlyHeader:
    """A parsed PLY header: format, elements in file order, header size in bytes and lines."""

    fmt: str
    elements: list[PlyElement]
    n_bytes: int
    n_lines: int


def _fail(path: Path, message: str) -> PointCloudFormatError:
    return PointCloudFormatError(f'{path}: not a valid PLY file: {message}')


def _parse_property(path: Path, words: list[str]) -> tuple[str, str | None]:
    if len(words) == 5 and words[1] == 'list':
        for kind in words[2:4]:
            if kind not in PLY_TYPES:
                raise _fail(path, f'unknown property type {kind!r}')
        return words[4], None
    if len(words) != 3:
        raise _fail(path, f'malformed property line {" ".join(words)!r}')
    if words[1] not in PLY_TYPES:
        raise _fail(path, f'unknown property type {words[1]!r}')
    return words[2], words[1]


def read_ply_header(path: Path, stream: BinaryIO) -> PlyHeader:
    """Parse the header of a PLY file from ``stream`` (left positioned at the first data byte).

    Raises
    ------
    PointCloudFormatError
        When the magic number, format line, element or property lines are malformed.
    """
    if stream.readline(8).strip() != b'ply':
        raise _fail(path, 'it does not start with "ply"')
    fmt = None
    elements: list[PlyElement] = []
    n_bytes, n_lines = stream.tell(), 1
    while True:
        raw = stream.readline(4096)
        n_bytes += len(raw)
        n_lines += 1
        if not raw or n_bytes > _MAX_HEADER_BYTES:
            raise _fail(path, 'the header has no "end_header" line')
        words = raw.decode('ascii', errors='replace').split()
        if not words or words[0] in ('comment', 'obj_info'):
            continue
        if words[0] == 'end_header':
            break
        if words[0] == 'format':
            if len(words) != 3 or words[1] not in _FORMATS:
                raise _fail(path, f'unsupported format line {" ".join(words)!r}')
            fmt = words[1]
        elif words[0] == 'element':
            if len(words) != 3 or not words[2].isdigit():
                raise _fail(path, f'malformed element line {" ".join(words)!r}')
            elements.append(PlyElement(words[1], int(words[2]), []))
        elif words[0] == 'property':
            if not elements:
                raise _fail(path, 'a property line comes before any element line')
            elements[-1].properties.append(_parse_property(path, words))
        else:
            raise _fail(path, f'unexpected header line {" ".join(words)!r}')
    if fmt is None:
        raise _fail(path, 'the header has no "format" line')
    return PlyHeader(fmt, elements, n_bytes, n_lines)


def _vertex_element(path: Path, header: PlyHeader) -> tuple[PlyElement, list[PlyElement]]:
    """The ``vertex`` element and the elements stored before it."""
    for k, element in enumerate(header.elements):
        if element.name == 'vertex':
            names = [name for name, _ in element.properties]
            missing = [axis for axis in 'xyz' if axis not in names]
            if missing:
                raise _fail(path, f'the vertex element has no {"/".join(missing)} property')
            return element, header.elements[:k]
    raise _fail(path, 'it has no "vertex" element')


def _read_binary(path: Path, stream: BinaryIO, header: PlyHeader) -> np.ndarray:
    vertex, before = _vertex_element(path, header)
    order = _FORMATS[header.fmt]
    for element in before:
        if element.has_lists:
            raise _fail(path, f'element {element.name!r} with list properties before the '
                              'vertex element is not supported in binary files')
        stream.seek(element.count * element.dtype(order).itemsize, 1)
    if vertex.has_lists:
        raise _fail(path, 'list properties in the vertex element are not supported in binary '
                          'files')
    dtype = vertex.dtype(order)
    expected = vertex.count * dtype.itemsize
    data = stream.read(expected)
    if len(data) < expected:
        raise _fail(path, f'truncated: {vertex.count} vertices need {expected} bytes of data, '
                          f'found {len(data)}')
    rows = np.frombuffer(data, dtype=dtype, count=vertex.count)
    return np.column_stack([rows[axis].astype(np.float64) for axis in 'xyz'])


def _read_ascii(path: Path, header: PlyHeader) -> np.ndarray:
    vertex, before = _vertex_element(path, header)
    if vertex.has_lists:
        raise _fail(path, 'list properties in the vertex element are not supported')
    names = [name for name, _ in vertex.properties]
    columns = tuple(names.index(axis) for axis in 'xyz')
    skip = header.n_lines + sum(element.count for element in before)
    if vertex.count == 0:
        return np.empty((0, 3))
    try:
        rows = np.loadtxt(path, dtype=np.float64, skiprows=skip, max_rows=vertex.count,
                          usecols=columns, ndmin=2, encoding='ascii')
    except (ValueError, UnicodeDecodeError) as exc:
        detail = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise _fail(path, f'bad vertex data ({detail})') from None
    if len(rows) < vertex.count:
        raise _fail(path, f'truncated: the header announces {vertex.count} vertices, '
                          f'found {len(rows)}')
    return rows


def read_ply(path: str | Path) -> np.ndarray:
    """Read the vertex positions of a PLY file.

    Parameters
    ----------
    path : str or Path
        An ascii, binary_little_endian or binary_big_endian PLY file.

    Returns
    -------
    points : (N, 3) float64 ndarray [file units, normally m]
        ``x``, ``y``, ``z`` of every vertex, in file order.

    Raises
    ------
    PointCloudFormatError
        When the header or the data is malformed or truncated.
    """
    path = Path(path)
    with open(path, 'rb') as stream:
        header = read_ply_header(path, stream)
        if header.fmt == 'ascii':
            return _read_ascii(path, header)
        return _read_binary(path, stream, header)


def _ply_header(n: int, properties: list[tuple[str, str]], comments: list[str]) -> bytes:
    lines = ['ply', 'format binary_little_endian 1.0']
    lines += [f'comment {c}' for c in comments]
    lines.append(f'element vertex {n}')
    lines += [f'property {kind} {name}' for name, kind in properties]
    lines.append('end_header')
    return ('\n'.join(lines) + '\n').encode('ascii')


def _check_points(points: np.ndarray) -> np.ndarray:
    points = np.asarray(points)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f'points must have shape (N, 3), got {points.shape}')
    return points


FLOAT32_SAFE_EXTENT = 8192.0
"""Largest |coordinate| [m] that float32 stores to better than 1 mm (its spacing there)."""


def needs_double(points: np.ndarray) -> bool:
    """Whether float32 would round ``points`` : (N, 3) [m] by more than 1 mm (e.g. UTM)."""
    finite = np.abs(points[np.isfinite(points)])
    return bool(finite.size) and float(finite.max()) > FLOAT32_SAFE_EXTENT


def _coordinate_type(points: np.ndarray, double: bool | None = None) -> tuple[str, str]:
    """PLY type and numpy code of the coordinates: ``('double', '<f8')`` or ``('float', '<f4')``.

    ``double`` None = double only when float32 would round ``points`` by more than 1 mm.
    """
    if double is None:
        double = needs_double(points)
    return ('double', '<f8') if double else ('float', '<f4')


def write_ply(path: str | Path, points: np.ndarray, *, double: bool | None = None,
              comments: tuple[str, ...] = ()) -> None:
    """Write ``points`` as a binary little-endian PLY with only ``x``, ``y``, ``z``.

    Parameters
    ----------
    path : str or Path
        Output file; written atomically (temporary file in the same folder, then replaced).
    points : (N, 3) ndarray [m]
        Positions.
    double : bool or None
        Store ``double`` instead of ``float`` coordinates; None = only when float32 would round
        them by more than 1 mm (:func:`needs_double`: georeferenced clouds).
    comments : tuple of str
        Header comment lines.
    """
    points = _check_points(points)
    kind, code = _coordinate_type(points, double)
    rows = np.empty(len(points), dtype=[('x', code), ('y', code), ('z', code)])
    for k, axis in enumerate('xyz'):
        rows[axis] = points[:, k]
    header = _ply_header(len(points), [(a, kind) for a in 'xyz'], list(comments))
    with atomic_path(path) as tmp, open(tmp, 'wb') as out:
        out.write(header)
        out.write(rows.tobytes())


def labelled_rows(points: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """Structured rows ``x, y, z``, ``room_id`` (int32), ``red, green, blue`` (uint8).

    The coordinates are float32, or float64 when float32 would round them by more than 1 mm
    (:func:`needs_double`).

    Parameters
    ----------
    points : (N, 3) ndarray [m]
    labels : (N,) int
        Room id per point, -1 = no room (grey).

    Returns
    -------
    rows : (N,) structured ndarray, little-endian
    """
    from ..render.palette import room_colours

    points = _check_points(points)
    labels = np.asarray(labels)
    if labels.shape != (len(points),):
        raise ValueError(f'labels must have shape ({len(points)},), got {labels.shape}')
    if labels.size and not np.issubdtype(labels.dtype, np.integer):
        raise ValueError(f'labels must be integers, got dtype {labels.dtype}')
    _, code = _coordinate_type(points)
    rows = np.empty(len(points), dtype=[
        ('x', code), ('y', code), ('z', code), ('room_id', '<i4'),
        ('red', 'u1'), ('green', 'u1'), ('blue', 'u1')])
    for k, axis in enumerate('xyz'):
        rows[axis] = points[:, k]
    rows['room_id'] = labels
    rgb = room_colours(labels)
    rows['red'], rows['green'], rows['blue'] = rgb[:, 0], rgb[:, 1], rgb[:, 2]
    return rows


def write_labelled_ply(path: str | Path, points: np.ndarray, labels: np.ndarray) -> None:
    """Write a binary little-endian PLY coloured by room.

    Each vertex has ``float x, y, z`` (``double`` for coordinates beyond 8 km, which float32
    would round by more than 1 mm), ``int room_id`` and ``uchar red, green, blue`` from
    :func:`room_segmentation.render.palette.room_colours` (one colour per room, grey for -1).

    Parameters
    ----------
    path : str or Path
        Output file; written atomically (temporary file in the same folder, then replaced).
    points : (N, 3) ndarray [m]
        Positions.
    labels : (N,) int
        Room id per point, -1 = no room.

    Raises
    ------
    ValueError
        When the shapes disagree (nothing is written).
    OSError
        When the file cannot be written (nothing is left behind).
    """
    rows = labelled_rows(points, labels)
    kind = 'double' if rows.dtype['x'].itemsize == 8 else 'float'
    properties = [('x', kind), ('y', kind), ('z', kind), ('room_id', 'int'),
                  ('red', 'uchar'), ('green', 'uchar'), ('blue', 'uchar')]
    header = _ply_header(len(rows), properties, ['room_id -1 = no room'])
    with atomic_path(path) as tmp, open(tmp, 'wb') as out:
        out.write(header)
        out.write(rows.tobytes())
