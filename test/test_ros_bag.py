"""``room-segmentation bag`` and ``replay``: real bags written and read with rosbags.

The bag round trips need no ROS runtime; the replay test (marker ``ros``) publishes over real
DDS (localhost only, a ROS_DOMAIN_ID of its own) to a subscriber in this process.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
import warnings

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from room_segmentation.core import SegmentationParams, segment_rooms, segment_storeys
from room_segmentation.core.outlines import ring_area
from room_segmentation.core.room_ids import carry_room_ids
from room_segmentation.io.axes import from_z_up, to_z_up
from room_segmentation.render.palette import room_colours
from room_segmentation.ros import bag_tools
from room_segmentation.ros.pointcloud2 import cloud_to_xyz, read_labelled_cloud
from room_segmentation.simulation import make_demo_building

TOPIC = '/map'
ROS2 = get_typestore(Stores.ROS2_JAZZY)
ROS1 = get_typestore(Stores.ROS1_NOETIC)


def cloud(store, points: np.ndarray, sec: int, ros1: bool = False):
    """A float32 x, y, z PointCloud2 of the type store ``store`` (ROS 1 or ROS 2)."""
    t = store.types
    header_cls = t['std_msgs/msg/Header']
    stamp = t['builtin_interfaces/msg/Time'](sec=sec, nanosec=0)
    header = (header_cls(seq=sec, stamp=stamp, frame_id='map') if ros1
              else header_cls(stamp=stamp, frame_id='map'))
    fields = [t['sensor_msgs/msg/PointField'](name=n, offset=4 * k, datatype=7, count=1)
              for k, n in enumerate('xyz')]
    data = np.ascontiguousarray(points, dtype='<f4').view(np.uint8).reshape(-1)
    return t['sensor_msgs/msg/PointCloud2'](
        header=header, height=1, width=len(points), fields=fields, is_bigendian=False,
        point_step=12, row_step=12 * len(points), data=data, is_dense=True)


@pytest.fixture(scope='module')
def clouds():
    """Three clouds: a partial map, a bigger one, the whole simulated building (last)."""
    points, _ = make_demo_building(seed=1, n_points=25_000)
    rng = np.random.default_rng(1)
    order = rng.permutation(len(points))
    parts = [points[np.sort(order[:n])] for n in (200, len(points) // 2)] + [points]
    return [p.astype(np.float32).astype(np.float64) for p in parts]


@pytest.fixture(scope='module')
def expected(clouds):
    """The library's segmentation of the last (whole-building) cloud."""
    return segment_rooms(clouds[-1], SegmentationParams())


def write_bag(path, clouds, storage: str):
    """A bag with ``clouds`` on /map at t = 1, 2, 3 s (rosbag2 sqlite3/mcap or ROS 1)."""
    if storage == 'ros1':
        with Writer1(path) as writer:
            conn = writer.add_connection(TOPIC, 'sensor_msgs/msg/PointCloud2', typestore=ROS1)
            for k, points in enumerate(clouds, start=1):
                raw = ROS1.serialize_ros1(cloud(ROS1, points, k, ros1=True),
                                          'sensor_msgs/msg/PointCloud2')
                writer.write(conn, k * 10**9, raw)
        return path
    plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
    with Writer(path, version=9, storage_plugin=plugin) as writer:
        conn = writer.add_connection(TOPIC, 'sensor_msgs/msg/PointCloud2', typestore=ROS2)
        other = writer.add_connection('/chatter', 'std_msgs/msg/String', typestore=ROS2)
        for k, points in enumerate(clouds, start=1):
            writer.write(conn, k * 10**9,
                         ROS2.serialize_cdr(cloud(ROS2, points, k), 'sensor_msgs/msg/PointCloud2'))
            writer.write(other, k * 10**9, ROS2.serialize_cdr(
                ROS2.types['std_msgs/msg/String'](data='hi'), 'std_msgs/msg/String'))
    return path


def bag_args(*argv: str):
    import argparse

    return bag_tools.configure_bag_parser(argparse.ArgumentParser()).parse_args(list(argv))


def read_outputs(path):
    """{topic: [(timestamp, message), ...]} of a bag."""
    out: dict[str, list] = {}
    with AnyReader([path], default_typestore=ROS2) as reader:
        for conn, stamp, raw in reader.messages():
            out.setdefault(conn.topic, []).append((stamp, reader.deserialize(raw, conn.msgtype)))
    return out


@pytest.mark.parametrize('storage', ['sqlite3', 'mcap', 'ros1'])
def test_bag_round_trip(tmp_path, clouds, expected, storage):
    in_bag = write_bag(tmp_path / ('in.bag' if storage == 'ros1' else 'in'), clouds, storage)
    assert bag_tools.run_bag(bag_args(str(in_bag), '--topic', TOPIC)) == 0
    out_bag = tmp_path / 'in_rooms'
    expected_storage = 'mcap' if storage == 'mcap' else 'sqlite3'
    assert any(out_bag.glob(f'*.{"mcap" if expected_storage == "mcap" else "db3"}'))
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([in_bag.name, 'in_rooms'])
    outputs = read_outputs(out_bag)
    assert set(outputs) == set(bag_tools.OUTPUT_TOPICS)
    seg = expected
    (stamp, labelled), = outputs['/rooms/cloud']
    assert stamp == 3 * 10**9 and labelled.header.stamp.sec == 3
    assert labelled.header.frame_id == 'map'
    xyz, room_ids, rgb = read_labelled_cloud(labelled)
    np.testing.assert_allclose(xyz, clouds[-1], atol=1e-6)
    assert seg.n_rooms >= 2
    np.testing.assert_array_equal(room_ids, seg.labels)
    np.testing.assert_array_equal(rgb, room_colours(seg.labels))
    (_, room_map), = outputs['/rooms/room_map']
    cells = np.asarray(room_map.data).reshape(room_map.info.height, room_map.info.width).T
    np.testing.assert_array_equal(cells, seg.room_map)
    (_, pf_map), = outputs['/rooms/pf_map']
    assert pf_map.info.resolution == pytest.approx(seg.grid.voxel_size)
    assert np.asarray(pf_map.data).max() == 100
    # the rooms with their outlines, as the node publishes them (the definitions travel
    # in the bag: the reader has only the stock Jazzy types)
    (_, listed), = outputs['/rooms/list']
    assert [r.room_id for r in listed.rooms] == [r.room_id for r in seg.rooms]
    for msg, room in zip(listed.rooms, seg.rooms):
        assert msg.area_m2 == pytest.approx(room.area_m2)
        assert msg.height_m == pytest.approx(room.height_m)
        assert msg.volume_m3 == pytest.approx(room.volume_m3)
        assert msg.floor_z == pytest.approx(room.floor_z)
        area = 0.0
        for ring in msg.outline:
            signed = ring_area([[p.x, p.y] for p in ring.points])
            assert (signed < 0) == ring.hole
            area += signed
        assert area == pytest.approx(room.area_m2)
    assert [(c.room_a, c.room_b, c.width_m) for c in listed.connections] == [
        (*c.rooms, pytest.approx(c.width_m)) for c in seg.connections]


def test_bag_without_the_interface_definitions_has_no_room_list(tmp_path, clouds, capsys,
                                                                 monkeypatch):
    # a machine where room_segmentation_interfaces is not built: the other topics are
    # written and one note says why the list is missing
    monkeypatch.setattr(bag_tools, 'interface_definitions', lambda: None)
    in_bag = write_bag(tmp_path / 'in', clouds[-1:], 'sqlite3')
    assert bag_tools.run_bag(bag_args(str(in_bag), '--topic', TOPIC)) == 0
    assert set(read_outputs(tmp_path / 'in_rooms')) == set(bag_tools.OUTPUT_TOPICS) - {
        '/rooms/list'}
    notes = [line for line in capsys.readouterr().err.splitlines() if 'note' in line]
    assert len(notes) == 1 and 'no /rooms/list' in notes[0]
    assert 'scripts/build_interfaces.sh' in notes[0]


def test_bag_outline_tolerance_writes_the_simplified_outlines(tmp_path, clouds, expected):
    in_bag = write_bag(tmp_path / 'in', clouds[-1:], 'sqlite3')
    assert bag_tools.run_bag(bag_args(str(in_bag), '--topic', TOPIC,
                                      '--outline-tolerance', '0.3')) == 0
    (_, listed), = read_outputs(tmp_path / 'in_rooms')['/rooms/list']
    simplified = expected.room_outlines(0.3)
    for msg, room in zip(listed.rooms, expected.rooms):
        want = [ring for piece in simplified[room.room_id] for ring in piece]
        got = [np.array([[p.x, p.y] for p in ring.points]) for ring in msg.outline]
        assert len(got) == len(want) and all(np.allclose(a, b) for a, b in zip(got, want))
    exact = sum(len(r) for pieces in expected.room_outlines().values() for rings in pieces
                for r in rings)
    assert sum(len(ring.points) for msg in listed.rooms for ring in msg.outline) < exact


def test_bag_with_y_up_cloud(tmp_path, clouds, expected):
    """A y-up recording of the building: same labels, maps oriented into the input frame."""
    y_up = from_z_up(clouds[-1], 'y')
    in_bag = write_bag(tmp_path / 'in', [y_up], 'sqlite3')
    assert bag_tools.run_bag(bag_args(str(in_bag), '--topic', TOPIC, '--up', 'y')) == 0
    outputs = read_outputs(tmp_path / 'in_rooms')
    (_, labelled), = outputs['/rooms/cloud']
    xyz, room_ids, _ = read_labelled_cloud(labelled)
    np.testing.assert_allclose(xyz, y_up.astype(np.float32), atol=1e-6)
    z_up = to_z_up(y_up.astype(np.float32).astype(np.float64), 'y')
    np.testing.assert_array_equal(room_ids, segment_rooms(z_up).labels)
    (_, room_map), = outputs['/rooms/room_map']
    q = room_map.info.origin.orientation
    np.testing.assert_allclose([q.x, q.y, q.z, q.w], [-np.sqrt(0.5), 0, 0, np.sqrt(0.5)])
    corner = room_map.info.origin.position
    # the map's corner is the z-up grid origin expressed in the y-up input frame
    grid_origin = to_z_up(np.array([[corner.x, corner.y, corner.z]]), 'y')[0]
    assert grid_origin[2] == pytest.approx(z_up[:, 2].min(), abs=expected.grid.voxel_size)


@pytest.mark.parametrize('map_storey', [0, 1, 4])
def test_bag_with_two_storeys(tmp_path, clouds, map_storey):
    """Every storey labelled (as segment_storeys labels it); the maps of --map-storey."""
    lower = clouds[-1]
    stacked = np.vstack([lower, lower + [0.0, 0.0, np.ptp(lower[:, 2]) + 0.3]])
    stacked = stacked.astype(np.float32).astype(np.float64)
    in_bag = write_bag(tmp_path / 'in', [stacked], 'sqlite3')
    assert bag_tools.run_bag(bag_args(str(in_bag), '--topic', TOPIC,
                                      '--map-storey', str(map_storey))) == 0
    outputs = read_outputs(tmp_path / 'in_rooms')
    building = segment_storeys(stacked)
    assert len(building.storeys) == 2 and all(s is not None for s in building.storeys)
    (_, labelled), = outputs['/rooms/cloud']
    _, room_ids, _ = read_labelled_cloud(labelled)
    np.testing.assert_array_equal(room_ids, building.labels)
    shown = building.storeys[min(map_storey, 1)]  # storey 4 is not there: the nearest, 1
    (_, room_map), = outputs['/rooms/room_map']
    cells = np.asarray(room_map.data).reshape(room_map.info.height, room_map.info.width).T
    np.testing.assert_array_equal(cells, np.minimum(shown.room_map, 127))
    assert room_map.info.origin.position.z == pytest.approx(shown.grid.origin[2])


def test_bag_every_nth_skips_clouds_that_cannot_be_segmented(tmp_path, clouds, capsys):
    in_bag = write_bag(tmp_path / 'in', clouds, 'sqlite3')
    out = tmp_path / 'every'
    args = bag_args(str(in_bag), '--topic', TOPIC, '--every', '1', '--output', str(out),
                    '--storage', 'mcap')
    assert bag_tools.run_bag(args) == 0
    stamps = [s for s, _ in read_outputs(out)['/rooms/cloud']]
    assert stamps == [2 * 10**9, 3 * 10**9]  # the 200-point cloud is too small
    assert 'cloud 0 (t=1.000 s) skipped' in capsys.readouterr().err
    assert any(out.glob('*.mcap'))


def test_bag_every_nth_carries_the_room_ids_from_cloud_to_cloud(tmp_path, clouds):
    # the west part of the building, then all of it: the second cloud's rooms keep the ids
    # of the first's (core.room_ids), as the node's stable_room_ids; --fresh-room-ids does not
    west = clouds[-1][clouds[-1][:, 0] < 7.5]
    in_bag = write_bag(tmp_path / 'in', [west, clouds[-1]], 'sqlite3')
    first, whole = segment_storeys(west), segment_storeys(clouds[-1])
    carried = carry_room_ids(first, whole)
    assert not np.array_equal(carried.labels, whole.labels)     # the ids do move here
    for extra, labels in (((), carried.labels), (('--fresh-room-ids',), whole.labels)):
        out = tmp_path / f'out{len(extra)}'
        args = bag_args(str(in_bag), '--topic', TOPIC, '--every', '1', '--output', str(out),
                        *extra)
        assert bag_tools.run_bag(args) == 0
        clouds_out = [m for _, m in read_outputs(out)['/rooms/cloud']]
        np.testing.assert_array_equal(read_labelled_cloud(clouds_out[0])[1], first.labels)
        np.testing.assert_array_equal(read_labelled_cloud(clouds_out[1])[1], labels)


@pytest.mark.parametrize('argv, message', [
    (['--topic', '/nope'], 'topic /nope is not in the bag (topics: /chatter, /map)'),
    (['--topic', '/chatter'], 'has type std_msgs/msg/String'),
    (['--topic', TOPIC, '--every', '0'], '--every must be >= 1'),
    (['--topic', TOPIC, '--map-storey', '-1'], '--map-storey must be >= 0'),
    (['--topic', TOPIC, '--outline-tolerance', '-1'],
     '--outline-tolerance must be a number in [0, 5], got -1'),
    (['--topic', TOPIC, '--output', 'in'], 'exists already'),
])
def test_bag_errors_are_one_line_and_write_nothing(tmp_path, clouds, capsys, argv, message):
    in_bag = write_bag(tmp_path / 'in', clouds[:1], 'sqlite3')
    argv = [str(tmp_path / a) if a == 'in' else a for a in argv]
    assert bag_tools.run_bag(bag_args(str(in_bag), *argv)) == 1
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ['in']


def test_bag_single_cloud_failure_and_missing_bag(tmp_path, clouds, capsys):
    in_bag = write_bag(tmp_path / 'in', clouds[:1], 'mcap')  # only the 200-point cloud
    assert bag_tools.run_bag(bag_args(str(in_bag), '--topic', TOPIC)) == 1
    assert capsys.readouterr().err.startswith('room-segmentation: error:')
    assert sorted(p.name for p in tmp_path.iterdir()) == ['in']
    assert bag_tools.run_bag(bag_args(str(tmp_path / 'missing'), '--topic', TOPIC)) == 1
    assert 'no such file or folder' in capsys.readouterr().err


def test_selected_indices():
    assert bag_tools.selected_indices(0, None) == []
    assert bag_tools.selected_indices(5, None) == [4]
    assert bag_tools.selected_indices(7, 3) == [0, 3, 6]


@pytest.mark.ros
def test_replay_publishes_the_clouds_onto_a_live_topic(tmp_path, clouds):
    rclpy = pytest.importorskip('rclpy')
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', DeprecationWarning)  # lark imports sre_parse
        import rosidl_generator_py  # noqa: F401
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import PointCloud2

    in_bag = write_bag(tmp_path / 'in', clouds, 'mcap')
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               ROS_DOMAIN_ID=str(101 - os.getpid() % 50), ROS_LOG_DIR=str(tmp_path / 'log'))
    context = rclpy.Context()
    saved = {k: os.environ.get(k) for k in ('ROS_AUTOMATIC_DISCOVERY_RANGE', 'ROS_DOMAIN_ID')}
    os.environ.update({k: env[k] for k in saved})
    rclpy.init(context=context)
    try:
        node = rclpy.create_node('replay_probe', context=context)
        received = []
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
        node.create_subscription(PointCloud2, 'cloud_in', received.append, qos)
        proc = subprocess.Popen(
            [sys.executable, '-m', 'room_segmentation.ros.bag_tools', 'replay', str(in_bag),
             '--topic', TOPIC, '--publish-topic', 'cloud_in', '--rate', '4', '--hold', '3',
             '--wait-subscriber', '20'],
            env=env, stderr=subprocess.PIPE, text=True)
        end = time.monotonic() + 60
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        while len(received) < 3 and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 0, err
        assert 'published 3 clouds' in err
        assert [m.width for m in received] == [len(c) for c in clouds]
        np.testing.assert_allclose(cloud_to_xyz(received[-1]), clouds[-1], atol=1e-6)
        assert received[-1].header.frame_id == 'map'
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
