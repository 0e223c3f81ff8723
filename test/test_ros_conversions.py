"""PointCloud2 <-> numpy and Segmentation -> map messages, checked against brute force.

Messages are built with the ``rosbags`` classes (no ROS runtime needed); the rclpy classes are
checked in one test with marker ``ros``.
"""

from __future__ import annotations

import struct

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from room_segmentation.core import Room, Segmentation, SegmentationParams, VoxelGrid
from room_segmentation.io.axes import from_z_up, to_z_up
from room_segmentation.ros import conversions
from room_segmentation.ros.msg_types import rosbags_types
from room_segmentation.ros.pointcloud2 import (
    CloudFormatError,
    cloud_to_xyz,
    labelled_cloud,
    pack_rgb,
    read_labelled_cloud,
    unpack_rgb,
)

TYPES = rosbags_types(get_typestore(Stores.ROS2_JAZZY))
FORMATS = {1: 'b', 2: 'B', 3: 'h', 4: 'H', 5: 'i', 6: 'I', 7: 'f', 8: 'd'}


def packed_cloud(rows: list[list[tuple]], fields: list[tuple], point_step: int,
                 big_endian: bool = False, row_padding: int = 0):
    """A PointCloud2 packed point by point with ``struct`` (the brute-force reference).

    ``rows`` holds per point a tuple of values in the order of ``fields`` = (name, offset,
    datatype).
    """
    order = '>' if big_endian else '<'
    width = len(rows[0]) if rows else 0
    row_step = width * point_step + row_padding
    data = bytearray(row_step * len(rows))
    for r, row in enumerate(rows):
        for c, values in enumerate(row):
            base = r * row_step + c * point_step
            for (_, offset, datatype), value in zip(fields, values):
                struct.pack_into(order + FORMATS[datatype], data, base + offset, value)
    return TYPES.PointCloud2(
        header=TYPES.Header(stamp=TYPES.Time(sec=0, nanosec=0), frame_id='f'),
        height=len(rows), width=width,
        fields=[TYPES.PointField(name=n, offset=o, datatype=d, count=1) for n, o, d in fields],
        is_bigendian=big_endian, point_step=point_step, row_step=row_step,
        data=np.frombuffer(bytes(data), dtype=np.uint8), is_dense=False)


@pytest.mark.parametrize('big_endian', [False, True])
@pytest.mark.parametrize('datatype', [7, 8])
def test_any_layout_organized_with_padding(big_endian, datatype):
    rng = np.random.default_rng(3)
    values = rng.normal(size=(3, 4, 3)) * 10
    values[1, 2, 0] = np.nan
    values[2, 0, 2] = np.inf
    size = 4 if datatype == 7 else 8
    # z first, an int16 'intensity' in between, x last; 5 spare bytes per point
    fields = [('z', 0, datatype), ('intensity', size, 3), ('y', size + 2, datatype),
              ('x', 2 * size + 2, datatype)]
    point_step = 3 * size + 2 + 5
    rows = [[(v[2], 7, v[1], v[0]) for v in row] for row in values]
    msg = packed_cloud(rows, fields, point_step, big_endian, row_padding=6)
    expected = values.reshape(-1, 3)
    if datatype == 7:
        expected = expected.astype(np.float32).astype(np.float64)
    all_points = cloud_to_xyz(msg, skip_nonfinite=False)
    np.testing.assert_array_equal(all_points, expected)
    finite = cloud_to_xyz(msg)
    np.testing.assert_array_equal(finite, expected[np.isfinite(expected).all(axis=1)])
    assert len(finite) == 10


def test_bytes_data_is_accepted():
    msg = packed_cloud([[(1.0, 2.0, 3.0)]], [('x', 0, 7), ('y', 4, 7), ('z', 8, 7)], 12)
    msg.data = bytes(msg.data)
    np.testing.assert_array_equal(cloud_to_xyz(msg), [[1.0, 2.0, 3.0]])


XYZ = [('x', 0, 7), ('y', 4, 7), ('z', 8, 7)]


def _broken(change: str):
    msg = packed_cloud([[(1.0, 2.0, 3.0)] * 4], XYZ, 12)
    if change == 'no z':
        msg.fields = msg.fields[:2]
    elif change == 'point_step':
        msg.point_step, msg.row_step = 8, 32
    elif change == 'row_step':
        msg.row_step = 40
    elif change == 'length':
        msg.width = 5
        msg.row_step = 60
    elif change == 'int x':
        msg.fields[0].datatype = 5
    elif change == 'count':
        msg.fields[1].count = 2
    elif change == 'datatype 9':
        msg.fields[2].datatype = 9
    elif change == 'empty':
        msg.width, msg.row_step, msg.data = 0, 0, np.zeros(0, np.uint8)
    elif change == '0 x 0':
        msg.width = msg.height = msg.row_step = 0
        msg.data = np.zeros(0, np.uint8)
    return msg


@pytest.mark.parametrize('change, message', [
    ('no z', 'cloud has no z field (fields: x, y); need x, y and z'),
    ('point_step', "field 'z' (offset 8, 4 bytes) does not fit in point_step 8"),
    ('row_step', 'row_step 40 is less than width 4 x point_step 12'),
    ('length', 'data has 48 bytes but row_step 60 x height 1 = 60'),
    ('int x', "field 'x' has datatype 5; only float32 (7) and float64 (8)"),
    ('count', "field 'y' has count 2, expected 1"),
    ('datatype 9', "field 'z' has unknown datatype 9"),
    ('empty', 'cloud is empty (0 x 1 points)'),
    ('0 x 0', 'cloud is empty (0 x 0 points)'),
])
def test_malformed_clouds_raise_one_line(change, message):
    with pytest.raises(CloudFormatError) as info:
        cloud_to_xyz(_broken(change))
    assert message in str(info.value) and '\n' not in str(info.value)


def test_rgb_packing():
    rgb = np.array([[255, 0, 0], [0, 255, 0], [1, 2, 3]], dtype=np.uint8)
    packed = pack_rgb(rgb)
    assert packed.dtype == np.float32
    assert packed[0].view(np.uint32) == 0x00FF0000 and packed[2].view(np.uint32) == 0x010203
    np.testing.assert_array_equal(unpack_rgb(packed), rgb)


def test_labelled_cloud_round_trip():
    rng = np.random.default_rng(0)
    points = rng.uniform(-5, 5, size=(50, 3))
    ids = rng.integers(-1, 4, size=50).astype(np.int32)
    rgb = conversions.point_colours(ids)
    header = TYPES.Header(stamp=TYPES.Time(sec=5, nanosec=6), frame_id='map')
    msg = labelled_cloud(TYPES, header, points, ids, rgb)
    assert (msg.point_step, msg.row_step, msg.width, msg.height) == (20, 1000, 50, 1)
    xyz, back_ids, back_rgb = read_labelled_cloud(msg)
    np.testing.assert_array_equal(xyz, points.astype(np.float32))
    np.testing.assert_array_equal(back_ids, ids)
    np.testing.assert_array_equal(back_rgb, rgb)
    # the same room has the same colour, different rooms differ, -1 is grey
    for k in range(4):
        assert len({tuple(c) for c in rgb[ids == k]}) == 1
    assert len({tuple(rgb[ids == k][0]) for k in range(4)}) == 4
    assert (rgb[ids == -1] == 128).all()


def _segmentation(room_map: np.ndarray, pf_map: np.ndarray) -> Segmentation:
    nx, ny = room_map.shape
    grid = VoxelGrid(origin=np.array([-1.0, 2.0, 0.5]), voxel_size=0.2, shape=(nx, ny, 3))
    rooms = []
    for k in sorted(set(room_map[room_map >= 0].tolist())):
        cells = np.argwhere(room_map == k)
        rooms.append(Room(k, len(cells), len(cells) * 0.04, np.array([k, k + 1.0, 1.0]),
                          np.array([0.0, 0.0, 0.5]), np.array([1.0, 2.0, 2.5])))
    empty = np.zeros((nx, ny, 3), bool)
    return Segmentation(labels=np.zeros(0, np.int32), grid=grid, pf_map=pf_map,
                        room_map=room_map, rooms=rooms, dominant_directions=np.eye(3)[:2],
                        interior_mask=empty, busy=empty,
                        potential_field=np.zeros((nx, ny, 3), np.float32),
                        params=SegmentationParams())


def test_occupancy_grids_cell_order_and_encodings():
    room_map = np.full((5, 3), -1, np.int32)
    room_map[0, 0], room_map[4, 1], room_map[2, 2] = 0, 1, 300
    pf_map = np.full((5, 3), np.nan, np.float32)
    pf_map[0, 0], pf_map[4, 1], pf_map[2, 2], pf_map[1, 0] = 2.0, 0.5, 1.0, 0.0
    seg = _segmentation(room_map, pf_map)
    header = TYPES.Header(stamp=TYPES.Time(sec=1, nanosec=0), frame_id='map')
    grid = conversions.room_map_grid(TYPES, header, seg)
    assert (grid.info.width, grid.info.height, grid.info.resolution) == (5, 3, 0.2)
    assert (grid.info.origin.position.x, grid.info.origin.position.y) == (-1.0, 2.0)
    for i in range(5):
        for j in range(3):
            expected = room_map[i, j] if room_map[i, j] < 127 else conversions.ROOM_ID_OVERFLOW
            assert grid.data[j * 5 + i] == expected
    pf = conversions.pf_map_grid(TYPES, header, seg).data
    assert (pf[0], pf[1 * 5 + 4], pf[2 * 5 + 2], pf[1]) == (100, 25, 50, 0)
    assert (pf == -1).sum() == 11


def test_scaled_pf_map_without_positive_values():
    np.testing.assert_array_equal(conversions.scaled_pf_map(np.array([[np.nan, 0.0]])),
                                  [[-1, 0]])


@pytest.mark.parametrize('up_axis', ['z', 'y'])
def test_outline_rings_in_the_input_frame(up_axis):
    # an L of 4 cells and a neighbour, on a grid at (10, -2) with 0.5 m cells; the room's
    # floor at 0.3 m (a stray point at 0.1 m): its one ring has 6 corners, at the floor, in the
    # input frame
    from core_fixtures import map_segmentation

    from room_segmentation.core.result import Room

    room_map = np.full((6, 5), -1)
    room_map[1:4, 1:3] = 2
    room_map[4, 1] = 2
    room_map[1, 3] = 5
    seg = map_segmentation(VoxelGrid(np.array([10.0, -2.0, 0.0]), 0.5, (6, 5, 4)), room_map, [])
    room = Room(room_id=2, point_count=9, area_m2=1.25, centroid=np.zeros(3),
                bbox_min=np.array([0.0, 0.0, 0.1]), bbox_max=np.ones(3), floor_z=0.3)
    (ring, hole), = conversions.outline_rings(seg, room, up_axis)
    assert not hole
    corners = [[1, 1], [5, 1], [5, 2], [4, 2], [4, 3], [1, 3]]   # counter-clockwise
    z_up = np.column_stack([10.0 + 0.5 * np.array(corners, dtype=float)[:, 0],
                            -2.0 + 0.5 * np.array(corners, dtype=float)[:, 1],
                            np.full(6, 0.3)])
    np.testing.assert_allclose(ring, from_z_up(z_up, up_axis))
    if up_axis == 'y':
        np.testing.assert_allclose(ring[:, 1], 0.3)               # the floor's height is y


def _rotate(q, v):
    x, y, z, w = q
    u = np.array([x, y, z])
    return v + 2 * w * np.cross(u, v) + 2 * np.cross(u, np.cross(u, v))


@pytest.mark.parametrize('up_axis', ['z', 'y'])
def test_up_axis_rotation_and_map_orientation(up_axis):
    rng = np.random.default_rng(2)
    points = rng.normal(size=(20, 3))
    z_up = to_z_up(points, up_axis)
    np.testing.assert_allclose(from_z_up(z_up, up_axis), points)
    if up_axis == 'y':
        np.testing.assert_allclose(z_up[:, 2], points[:, 1])  # input y becomes height
    q = conversions.map_orientation(up_axis)
    assert np.isclose(np.linalg.norm(q), 1.0)
    for p in z_up:  # the maps' orientation maps grid coordinates back to the input frame
        np.testing.assert_allclose(_rotate(q, p), from_z_up(p[None], up_axis)[0],
                                   atol=1e-12)
    with pytest.raises(ValueError, match="up axis must be one of z, y, got 'x'"):
        to_z_up(points, 'x')


@pytest.mark.ros
def test_rclpy_messages_and_parameter_descriptors():
    pytest.importorskip('rclpy')
    from room_segmentation.ros.msg_types import rclpy_types
    from room_segmentation.ros.parameters import NODE_PARAMETERS, declarations

    types = rclpy_types()
    header = types.Header(frame_id='map')
    points = np.arange(12, dtype=float).reshape(4, 3)
    ids = np.array([0, 1, -1, 1], np.int32)
    msg = labelled_cloud(types, header, points, ids, conversions.point_colours(ids))
    xyz, back, _ = read_labelled_cloud(msg)
    np.testing.assert_array_equal(xyz, points)
    np.testing.assert_array_equal(back, ids)
    declared = {name: (default, desc) for name, default, desc in declarations()}
    assert set(declared) == set(SegmentationParams.names()) | set(NODE_PARAMETERS)
    default, desc = declared['voxel_size']
    assert default == SegmentationParams().voxel_size
    assert (desc.floating_point_range[0].from_value, desc.floating_point_range[0].to_value) \
        == (0.01, 5.0)
    assert 'Voxel edge length' in desc.description and '(0.01, 5]' in desc.description
    _, desc = declared['hdbscan_min_samples']
    assert (desc.integer_range[0].from_value, desc.integer_range[0].to_value) == (1, 200)
    assert declared['input_qos_depth'][1].read_only
    assert "one of 'paper', 'persistence'" in declared['clustering'][1].description


@pytest.mark.ros
def test_a_room_off_the_room_map_gets_an_empty_outline_and_marker():
    # a room with points but no cell on the room map (none of its stacks is interior): its
    # Room message and its outline marker are empty, the other room's are not
    from core_fixtures import map_segmentation
    from geometry_msgs.msg import Point
    from std_msgs.msg import Header
    from visualization_msgs.msg import Marker

    from room_segmentation_interfaces.msg import OutlineRing
    from room_segmentation_interfaces.msg import Room as RoomMsg

    room_map = np.full((5, 5), -1)
    room_map[1:3, 1:4] = 0
    rooms = [Room(room_id=k, point_count=5, area_m2=a, centroid=np.ones(3),
                  bbox_min=np.zeros(3), bbox_max=np.ones(3)) for k, a in ((0, 6 * 0.04), (1, 0))]
    seg = map_segmentation(VoxelGrid(np.zeros(3), 0.2, (5, 5, 3)), room_map, rooms)
    messages = conversions.room_messages(RoomMsg, Point, seg, 'z', OutlineRing)
    assert [len(m.outline) for m in messages] == [1, 0]
    assert [len(r.points) for r in messages[0].outline] == [4]
    markers = conversions.room_markers(Header(frame_id='map'), seg).markers
    lines = {m.id: m for m in markers if m.ns == 'room_outlines'}
    (graph,) = [m for m in markers if m.ns == 'room_graph']     # one room on the map: no edge
    assert graph.type == Marker.LINE_LIST and len(graph.points) == 0
    assert len(lines[0].points) == 8 and len(lines[1].points) == 0


def test_the_room_graph_marker_joins_each_rooms_centroid_to_their_door():
    from core_fixtures import map_segmentation
    from std_msgs.msg import Header

    room_map = np.full((6, 3), -1)
    room_map[:3] = 0
    room_map[3:] = 1                              # they touch along x = 3 cells
    rooms = [Room(room_id=k, point_count=5, area_m2=0.36, centroid=np.array([x, 0.3, 1.2]),
                  bbox_min=np.array([0.0, 0.0, z]), bbox_max=np.ones(3))
             for k, x, z in ((0, 0.3, 0.1), (1, 0.9, 0.3))]
    seg = map_segmentation(VoxelGrid(np.zeros(3), 0.2, (6, 3, 3)), room_map, rooms)
    (c,) = seg.connections
    assert c.rooms == (0, 1) and c.width_m == pytest.approx(0.6)
    markers = conversions.room_markers(Header(frame_id='map'), seg, 'y').markers
    (graph,) = [m for m in markers if m.ns == 'room_graph']
    xyz = np.array([[p.x, p.y, p.z] for p in graph.points])
    # z-up (x, y, z) -> y-up input (x, z, -y); the door at (0.6, 0.3), floors 0.1 and 0.3
    np.testing.assert_allclose(xyz, [[0.3, 0.2, -0.3], [0.6, 0.2, -0.3],
                                     [0.9, 0.2, -0.3], [0.6, 0.2, -0.3]])
