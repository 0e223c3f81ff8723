"""sensor_msgs/PointCloud2 <-> numpy, with no dependency on sensor_msgs_py.

The readers are duck-typed: they accept rclpy messages and the message objects of the
``rosbags`` library alike (anything with ``height``, ``width``, ``fields``, ``is_bigendian``,
``point_step``, ``row_step`` and ``data``). The writer builds messages from a
:class:`~room_segmentation.ros.msg_types.MsgTypes` namespace, so the node (rclpy) and the bag
tools (rosbags) share one implementation.
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: PointField datatype constants (sensor_msgs/msg/PointField) -> numpy type codes.
POINTFIELD_DTYPES = {1: 'i1', 2: 'u1', 3: 'i2', 4: 'u2', 5: 'i4', 6: 'u4', 7: 'f4', 8: 'f8'}
INT32 = 5
FLOAT32 = 7


class CloudFormatError(ValueError):
    """A PointCloud2 that cannot be read as x, y, z points; the message is one line."""


def _field_dtype(field: Any, is_bigendian: bool) -> np.dtype:
    code = POINTFIELD_DTYPES.get(int(field.datatype))
    if code is None:
        raise CloudFormatError(
            f'field {field.name!r} has unknown datatype {field.datatype} (expected 1..8)')
    return np.dtype(('>' if is_bigendian else '<') + code)


def xyz_dtype(msg: Any) -> np.dtype:
    """Structured dtype that reads fields x, y, z (float32 or float64) out of one point.

    Parameters
    ----------
    msg : sensor_msgs/PointCloud2-like
        Only ``fields``, ``point_step`` and ``is_bigendian`` are used.

    Returns
    -------
    numpy.dtype
        Fields ``x``, ``y``, ``z`` at their offsets, ``itemsize == point_step``.

    Raises
    ------
    CloudFormatError
        A coordinate field is missing, not float32/float64, repeated (count != 1) or does not
        fit into ``point_step``.
    """
    by_name = {f.name: f for f in msg.fields}
    missing = [name for name in 'xyz' if name not in by_name]
    if missing:
        present = ', '.join(f.name for f in msg.fields) or 'none'
        raise CloudFormatError(
            f'cloud has no {"/".join(missing)} field (fields: {present}); need x, y and z')
    point_step = int(msg.point_step)
    names, formats, offsets = [], [], []
    for name in 'xyz':
        field = by_name[name]
        dtype = _field_dtype(field, bool(msg.is_bigendian))
        if dtype.kind != 'f':
            raise CloudFormatError(
                f'field {name!r} has datatype {field.datatype}; only float32 (7) and float64 (8)'
                ' coordinates are supported')
        if int(field.count) != 1:
            raise CloudFormatError(f'field {name!r} has count {field.count}, expected 1')
        if int(field.offset) < 0 or int(field.offset) + dtype.itemsize > point_step:
            raise CloudFormatError(
                f'field {name!r} (offset {field.offset}, {dtype.itemsize} bytes) does not fit in'
                f' point_step {point_step}')
        names.append(name)
        formats.append(dtype)
        offsets.append(int(field.offset))
    return np.dtype({'names': names, 'formats': formats, 'offsets': offsets,
                     'itemsize': point_step})


def _data_buffer(data: Any) -> np.ndarray:
    if isinstance(data, np.ndarray):
        return data.reshape(-1).view(np.uint8)
    return np.frombuffer(memoryview(data).cast('B'), dtype=np.uint8)


def cloud_to_xyz(msg: Any, skip_nonfinite: bool = True) -> np.ndarray:
    """Read the x, y, z coordinates of a PointCloud2, organized or not, either endianness.

    Parameters
    ----------
    msg : sensor_msgs/PointCloud2-like
        The cloud; ``row_step`` may include padding after ``width * point_step`` bytes.
    skip_nonfinite : bool
        Drop points with a NaN or infinite coordinate.

    Returns
    -------
    points : (N, 3) float64 ndarray [m]
        In row-major (row, column) order of the cloud.

    Raises
    ------
    CloudFormatError
        Empty cloud, no x/y/z, ``point_step`` or ``row_step`` too small, or a data length other
        than ``row_step * height``.
    """
    height, width = int(msg.height), int(msg.width)
    point_step, row_step = int(msg.point_step), int(msg.row_step)
    data = _data_buffer(msg.data)
    if height * width == 0:
        raise CloudFormatError(f'cloud is empty ({width} x {height} points)')
    dtype = xyz_dtype(msg)
    if row_step < width * point_step:
        raise CloudFormatError(
            f'row_step {row_step} is less than width {width} x point_step {point_step}')
    if data.size != row_step * height:
        raise CloudFormatError(
            f'data has {data.size} bytes but row_step {row_step} x height {height} ='
            f' {row_step * height}')
    rows = data.reshape(height, row_step)[:, :width * point_step]
    points = np.ascontiguousarray(rows).view(dtype).reshape(-1)
    xyz = np.empty((points.size, 3), dtype=np.float64)
    for k, name in enumerate('xyz'):
        xyz[:, k] = points[name]
    if skip_nonfinite:
        xyz = xyz[np.isfinite(xyz).all(axis=1)]
    return xyz


def pack_rgb(rgb: np.ndarray) -> np.ndarray:
    """Pack colours into the float32 ``rgb`` field RViz and PCL read.

    Parameters
    ----------
    rgb : (N, 3) uint8 ndarray
        Red, green, blue.

    Returns
    -------
    (N,) float32 ndarray
        The bits of ``0x00RRGGBB`` reinterpreted as float32.
    """
    rgb = np.asarray(rgb, dtype=np.uint32)
    packed = (rgb[:, 0] << 16) | (rgb[:, 1] << 8) | rgb[:, 2]
    return packed.astype(np.uint32).view(np.float32)


def unpack_rgb(packed: np.ndarray) -> np.ndarray:
    """Inverse of :func:`pack_rgb`: (N,) float32 -> (N, 3) uint8."""
    bits = np.asarray(packed, dtype=np.float32).view(np.uint32)
    return np.stack([(bits >> 16) & 255, (bits >> 8) & 255, bits & 255], axis=1).astype(np.uint8)


LABELLED_DTYPE = np.dtype({'names': ['x', 'y', 'z', 'room_id', 'rgb'],
                           'formats': ['<f4', '<f4', '<f4', '<i4', '<f4'],
                           'offsets': [0, 4, 8, 12, 16], 'itemsize': 20})
"""Layout of the published labelled cloud: x, y, z float32, room_id int32, rgb float32."""


def labelled_cloud(types: Any, header: Any, points: np.ndarray, room_ids: np.ndarray,
                   rgb: np.ndarray) -> Any:
    """Build the unorganized labelled PointCloud2 (little endian, dense).

    Parameters
    ----------
    types : MsgTypes
        Message classes (rclpy or rosbags) and array converters.
    header : std_msgs/Header
        Frame and stamp of the input cloud.
    points : (N, 3) float ndarray [m]
        Finite points.
    room_ids : (N,) int ndarray
        Room id per point, -1 = in no room.
    rgb : (N, 3) uint8 ndarray
        Colour per point.

    Returns
    -------
    sensor_msgs/PointCloud2
        Fields x, y, z (float32), room_id (int32), rgb (float32-packed); ``point_step`` 20.
    """
    n = len(points)
    table = np.empty(n, dtype=LABELLED_DTYPE)
    table['x'], table['y'], table['z'] = (points[:, k] for k in range(3))
    table['room_id'] = room_ids
    table['rgb'] = pack_rgb(rgb)
    fields = [types.PointField(name=name, offset=LABELLED_DTYPE.fields[name][1],
                               datatype=INT32 if name == 'room_id' else FLOAT32, count=1)
              for name in LABELLED_DTYPE.names]
    return types.PointCloud2(
        header=header, height=1, width=n, fields=fields, is_bigendian=False,
        point_step=LABELLED_DTYPE.itemsize, row_step=LABELLED_DTYPE.itemsize * n,
        data=types.uint8_array(table.view(np.uint8)), is_dense=True)


def read_labelled_cloud(msg: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read a cloud written by :func:`labelled_cloud` (or any cloud with room_id and rgb).

    Returns
    -------
    points : (N, 3) float64 ndarray [m]
    room_ids : (N,) int32 ndarray
    rgb : (N, 3) uint8 ndarray
    """
    points = cloud_to_xyz(msg, skip_nonfinite=False)
    by_name = {f.name: f for f in msg.fields}
    for name in ('room_id', 'rgb'):
        if name not in by_name:
            raise CloudFormatError(f'cloud has no {name!r} field')
    dtype = np.dtype({
        'names': ['room_id', 'rgb'],
        'formats': [_field_dtype(by_name['room_id'], msg.is_bigendian),
                    _field_dtype(by_name['rgb'], msg.is_bigendian)],
        'offsets': [int(by_name['room_id'].offset), int(by_name['rgb'].offset)],
        'itemsize': int(msg.point_step)})
    height, width, row_step = int(msg.height), int(msg.width), int(msg.row_step)
    rows = _data_buffer(msg.data).reshape(height, row_step)[:, :width * int(msg.point_step)]
    table = np.ascontiguousarray(rows).view(dtype).reshape(-1)
    return points, table['room_id'].astype(np.int32), unpack_rgb(table['rgb'])
