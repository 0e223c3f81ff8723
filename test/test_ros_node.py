"""The ROS 2 node across processes: real rclpy, real DDS (localhost only), no mocks.

One node subprocess serves the whole module; a probe node in the test process publishes a
simulated building and receives every output. ROS_DOMAIN_ID is derived from the pid so parallel
runs do not cross-talk.
"""

from __future__ import annotations

from contextlib import contextmanager
import os
from pathlib import Path
import signal
import subprocess
import sys
import time
import warnings

import numpy as np
import pytest
from scipy import ndimage

pytestmark = pytest.mark.ros

rclpy = pytest.importorskip('rclpy')
with warnings.catch_warnings():
    # rosidl_generator_py -> lark imports the deprecated sre_parse when a type is first used.
    warnings.simplefilter('ignore', DeprecationWarning)
    import rosidl_generator_py  # noqa: F401

from nav_msgs.msg import OccupancyGrid  # noqa: E402
from nav_msgs.srv import GetMap  # noqa: E402
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import PointCloud2, PointField  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

from room_segmentation.core import (  # noqa: E402
    BuildingSegmentation,
    SegmentationParams,
    segment_rooms,
    segment_storeys,
)
from room_segmentation.core.outlines import ring_area  # noqa: E402
from room_segmentation.core.room_ids import carry_room_ids  # noqa: E402
from room_segmentation.render.palette import room_colours  # noqa: E402
from room_segmentation.ros.pointcloud2 import read_labelled_cloud  # noqa: E402
from room_segmentation.simulation import make_demo_building  # noqa: E402
from room_segmentation.simulation.geometry import points_in_polygon  # noqa: E402
from room_segmentation_interfaces.msg import RoomArray  # noqa: E402
from room_segmentation_interfaces.srv import GetRoomId  # noqa: E402

FRAME = 'map'
TIMEOUT = 60.0
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
OUTPUTS = {'cloud': PointCloud2, 'pf_map': OccupancyGrid, 'room_map': OccupancyGrid,
           'markers': MarkerArray, 'list': RoomArray}


def xyz_cloud(points: np.ndarray, frame: str = FRAME, dtype: str = '<f4',
              padding: int = 0, stamp: int = 1234) -> PointCloud2:
    """An unorganized PointCloud2 with x, y, z of ``dtype`` and ``padding`` extra bytes."""
    dt = np.dtype(dtype)
    step = 3 * dt.itemsize + padding
    table = np.zeros((len(points), step), dtype=np.uint8)
    table[:, :3 * dt.itemsize] = np.ascontiguousarray(points, dtype=dt).view(np.uint8)
    msg = PointCloud2()
    msg.header.frame_id = frame
    msg.header.stamp.sec = stamp
    msg.height, msg.width = 1, len(points)
    datatype = PointField.FLOAT32 if dt.itemsize == 4 else PointField.FLOAT64
    msg.fields = [PointField(name=n, offset=k * dt.itemsize, datatype=datatype, count=1)
                  for k, n in enumerate('xyz')]
    msg.is_bigendian = dt.byteorder == '>'
    msg.point_step, msg.row_step = step, step * len(points)
    msg.data = table.tobytes()
    msg.is_dense = True
    return msg


class Probe:
    """A node in the test process: publishes clouds, records outputs, calls services."""

    def __init__(self) -> None:
        self.node = rclpy.create_node('probe')
        self.pub = self.node.create_publisher(PointCloud2, 'cloud_in', QoSProfile(
            depth=5, reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self.received: dict[str, list] = {name: [] for name in OUTPUTS}
        for name, cls in OUTPUTS.items():
            self.node.create_subscription(cls, f'rooms/{name}',
                                          lambda m, n=name: self.received[n].append(m), LATCHED)
        self.room_id = self.node.create_client(GetRoomId, 'rooms/get_room_id')
        self.room_map = self.node.create_client(GetMap, 'rooms/get_room_map')
        self.set_params = self.node.create_client(
            SetParameters, 'room_segmentation_node/set_parameters')

    def spin_until(self, predicate, timeout: float = TIMEOUT) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            rclpy.spin_once(self.node, timeout_sec=0.05)
        return predicate()

    def call(self, client, request):
        assert client.wait_for_service(timeout_sec=TIMEOUT), f'{client.srv_name} not available'
        future = client.call_async(request)
        assert self.spin_until(future.done, timeout=10.0), f'{client.srv_name}: no answer'
        return future.result()

    def room_at(self, x: float, y: float, frame: str = FRAME):
        request = GetRoomId.Request()
        request.point.header.frame_id = frame
        request.point.point.x, request.point.point.y, request.point.point.z = x, y, 1.0
        return self.call(self.room_id, request)

    def set_parameter(self, name: str, value: float | int | str | bool):
        if isinstance(value, bool):
            v = ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=value)
        elif isinstance(value, str):
            v = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
        elif isinstance(value, int):
            v = ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=value)
        else:
            v = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(value))
        p = Parameter(name=name, value=v)
        return self.call(self.set_params, SetParameters.Request(parameters=[p])).results[0]

    def counts(self) -> dict[str, int]:
        return {name: len(msgs) for name, msgs in self.received.items()}


@pytest.fixture(scope='module')
def ros_env(tmp_path_factory):
    """Localhost-only discovery and a ROS_DOMAIN_ID of our own, for us and the node."""
    env = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
           'ROS_DOMAIN_ID': str(1 + os.getpid() % 100),
           'ROS_LOG_DIR': str(tmp_path_factory.mktemp('ros_log'))}
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    yield dict(os.environ)
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


@pytest.fixture(scope='module')
def building():
    """A simulated 5-room building with a corridor (40k points) and the library's result.

    So sparse a scan is found as 6 to 8 rooms depending on its draw (30k points: 8 since the
    wall-stack rule, 6 before; 60k and 100k: 7 and 8 with or without it); at 40k it is the
    building's 6 rooms, on which the checks below rely.
    """
    points, _ = make_demo_building(seed=0, n_points=40_000)
    points32 = points.astype(np.float32).astype(np.float64)  # what the node reads
    params = SegmentationParams()
    return points32, segment_rooms(points32, params)


def node_command(params_file: Path) -> list[str]:
    """The command line that starts the node with ``params_file``."""
    return [sys.executable, '-m', 'room_segmentation.node', '--ros-args',
            '--params-file', str(params_file)]


def stop_node(proc: subprocess.Popen, interrupt: bool = True) -> None:
    """SIGINT the node (unless already sent) and wait for it; killed after 10 s."""
    if interrupt:
        proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


@contextmanager
def node_on_own_domain(ros_env, params_file: Path, offset: int, probe_name: str,
                       extra_args: tuple[str, ...] = ()):
    """A node subprocess on ROS_DOMAIN_ID + ``offset``, away from the session's node.

    Yields ``(probe node, executor, outcome)``; the node's merged stdout/stderr goes to
    ``outcome['log']`` (a file) as it runs. After the block the node is stopped with SIGINT,
    unless the block has sent it (and set ``outcome['interrupted']``), and ``outcome`` holds its
    ``returncode`` and its whole output ``out``.
    """
    domain = (int(ros_env['ROS_DOMAIN_ID']) + offset) % 101
    log_path = Path(ros_env['ROS_LOG_DIR']) / f'node_on_domain_offset_{offset}.log'
    with open(log_path, 'wb') as log:
        proc = subprocess.Popen(node_command(params_file) + list(extra_args),
                                env=dict(ros_env, ROS_DOMAIN_ID=str(domain)),
                                stdout=log, stderr=subprocess.STDOUT)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    outcome: dict = {'proc': proc, 'log': log_path}
    try:
        node = rclpy.create_node(probe_name, context=context)
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        yield node, executor, outcome
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
        stop_node(proc, interrupt='interrupted' not in outcome)
        outcome['out'] = log_path.read_text()
        outcome['returncode'] = proc.returncode


@pytest.fixture(scope='module')
def session(ros_env, building, tmp_path_factory):
    """The node subprocess, the probe, the answers before the first result, then the outputs."""
    folder = tmp_path_factory.mktemp('node')
    params_file = folder / 'params.yaml'
    params_file.write_text('room_segmentation_node:\n  ros__parameters:\n'
                           '    min_interval_s: 0.0\n    input_qos_durability: transient_local\n'
                           '    input_qos_depth: 5\n')
    log_path = folder / 'node.log'
    with open(log_path, 'wb') as log:
        proc = subprocess.Popen(node_command(params_file), env=ros_env, stdout=log,
                                stderr=subprocess.STDOUT)
    rclpy.init()
    probe = None
    try:
        probe = Probe()
        early = {'room_id': probe.room_at(1.0, 1.0),
                 'room_map': probe.call(probe.room_map, GetMap.Request())}
        probe.pub.publish(xyz_cloud(building[0]))
        assert probe.spin_until(lambda: all(probe.received.values())), \
            f'outputs missing: {probe.counts()}\n{log_path.read_text()[-3000:]}'
        yield {'probe': probe, 'proc': proc, 'early': early, 'log': log_path}
    finally:
        stop_node(proc)
        if probe is not None:
            probe.node.destroy_node()
        rclpy.shutdown()


def test_services_answer_before_the_first_result(session):
    early = session['early']
    assert not early['room_id'].found
    assert early['room_id'].room_id == -1
    assert 'no segmentation yet' in early['room_id'].message
    assert early['room_map'].map.info.width == 0 and len(early['room_map'].map.data) == 0


def test_labelled_cloud_matches_the_library(session, building):
    points, seg = building
    msg = session['probe'].received['cloud'][-1]
    assert [(f.name, f.datatype) for f in msg.fields] == [
        ('x', PointField.FLOAT32), ('y', PointField.FLOAT32), ('z', PointField.FLOAT32),
        ('room_id', PointField.INT32), ('rgb', PointField.FLOAT32)]
    assert msg.header.frame_id == FRAME and msg.header.stamp.sec == 1234
    xyz, room_ids, rgb = read_labelled_cloud(msg)
    np.testing.assert_allclose(xyz, points, atol=1e-6)
    assert seg.n_rooms >= 2
    np.testing.assert_array_equal(room_ids, seg.labels)
    np.testing.assert_array_equal(rgb, room_colours(seg.labels))


def grid_cells(grid: OccupancyGrid) -> np.ndarray:
    """(width, height) int8 cells of ``grid``, indexed [i, j] like the library's maps."""
    data = np.asarray(grid.data, dtype=np.int8)
    return data.reshape(grid.info.height, grid.info.width).T


def test_maps_match_the_library(session, building):
    _, seg = building
    received = session['probe'].received
    for grid in (received['pf_map'][-1], received['room_map'][-1]):
        assert grid.header.frame_id == FRAME
        assert grid.info.resolution == pytest.approx(seg.grid.voxel_size)
        assert (grid.info.width, grid.info.height) == seg.room_map.shape
        assert grid.info.origin.position.x == pytest.approx(seg.grid.origin[0])
        assert grid.info.origin.position.y == pytest.approx(seg.grid.origin[1])
    rooms = grid_cells(received['room_map'][-1])
    np.testing.assert_array_equal(rooms, np.where(seg.room_map < 0, -1, seg.room_map))
    pf = grid_cells(received['pf_map'][-1])
    known = np.isfinite(seg.pf_map)
    np.testing.assert_array_equal(pf < 0, ~known)
    expected = np.rint(100 * seg.pf_map[known] / np.nanmax(seg.pf_map))
    np.testing.assert_array_equal(pf[known], expected)
    assert pf.max() == 100


def test_room_list_and_markers(session, building):
    _, seg = building
    received = session['probe'].received
    rooms = received['list'][-1].rooms
    assert [r.room_id for r in rooms] == [r.room_id for r in seg.rooms]
    for msg, room in zip(rooms, seg.rooms):
        assert msg.point_count == room.point_count
        assert msg.area_m2 == pytest.approx(room.area_m2)
        assert msg.centroid.x == pytest.approx(room.centroid[0])
        assert msg.bbox_max.z == pytest.approx(room.bbox_max[2])
        assert msg.height_m == pytest.approx(room.height_m)    # the clear height and
        assert msg.volume_m3 == pytest.approx(room.volume_m3)  # volume of core.heights
        assert msg.floor_z == pytest.approx(room.floor_z, abs=1e-9)
        assert abs(msg.floor_z) < 0.05                          # the building's floor: z = 0
    # the room graph, as the library finds it
    connections = received['list'][-1].connections
    assert [(c.room_a, c.room_b) for c in connections] == [c.rooms for c in seg.connections]
    for msg, c in zip(connections, seg.connections):
        assert msg.width_m == pytest.approx(c.width_m)
        assert (msg.centre.x, msg.centre.y) == pytest.approx(tuple(c.centre_xy))
    markers = received['markers'][-1].markers
    assert markers[0].action == Marker.DELETEALL
    texts = {m.id: m.text for m in markers if m.type == Marker.TEXT_VIEW_FACING}
    assert texts == {r.room_id: str(r.room_id) for r in seg.rooms}
    outlines = [m for m in markers if m.ns == 'room_outlines']
    (graph,) = [m for m in markers if m.ns == 'room_graph']    # two lines per connection
    assert graph.type == Marker.LINE_LIST and len(graph.points) == 4 * len(seg.connections)
    assert len(outlines) == seg.n_rooms and all(len(m.points) >= 8 for m in outlines)
    for msg, room in zip(rooms, seg.rooms):
        _check_outline(msg, room, seg)


def _check_outline(msg, room, seg):
    """A Room message's outline encloses exactly its room-map cells (brute force, even-odd)."""
    i, j = np.meshgrid(np.arange(seg.room_map.shape[0]), np.arange(seg.room_map.shape[1]),
                       indexing='ij')
    centres = seg.grid.cell_centres_xy(np.column_stack([i.ravel(), j.ravel()]))
    inside = np.zeros(len(centres), dtype=bool)
    area = 0.0
    assert msg.outline and not msg.outline[0].hole
    for ring in msg.outline:
        xyz = np.array([[p.x, p.y, p.z] for p in ring.points])
        assert np.allclose(xyz[:, 2], room.floor_z)           # at the room's floor
        signed = ring_area(xyz[:, :2])
        assert (signed < 0) == ring.hole                        # holes clockwise
        area += signed
        inside ^= points_in_polygon(centres, xyz[:, :2])        # even-odd over the rings
    assert area == pytest.approx(room.area_m2)
    np.testing.assert_array_equal(inside.reshape(seg.room_map.shape),
                                  seg.room_map == room.room_id)


def test_get_room_id(session, building):
    _, seg = building
    probe = session['probe']
    for room in seg.rooms:
        cells = np.argwhere(seg.room_map == room.room_id)
        x, y = seg.grid.cell_centres_xy(cells[len(cells) // 2][None])[0]
        answer = probe.room_at(x, y)
        assert answer.found and answer.room_id == room.room_id, answer.message
        assert answer.room.area_m2 == pytest.approx(room.area_m2)
        assert answer.room.centroid.y == pytest.approx(room.centroid[1])
        _check_outline(answer.room, room, seg)                 # a navigation node's zone
        assert answer.map_header.frame_id == FRAME
    outside = probe.room_at(seg.grid.origin[0] - 50.0, 0.0)
    assert not outside.found and outside.room_id == -1
    assert 'outside' in outside.message
    x, y = seg.rooms[0].centroid[:2]
    other = probe.room_at(x, y, frame='odom')
    assert not other.found
    assert "'odom'" in other.message and f"'{FRAME}'" in other.message
    same = probe.room_at(x, y, frame='')
    assert same.room_id == int(seg.room_at(np.array([[x, y]]))[0])


def test_outline_tolerance_republishes_the_rooms_with_simplified_outlines(session, building):
    """Setting outline_tolerance republishes rooms/list and rooms/markers of the last result.

    The outlines are the library's simplified ones; rooms/get_room_id answers with them too.
    """
    _, seg = building
    probe = session['probe']

    def rings_of(msg) -> list[np.ndarray]:
        return [np.array([[p.x, p.y] for p in ring.points]) for ring in msg.outline]

    exact_points = sum(len(m.points) for m in probe.received['markers'][-1].markers)
    before = probe.counts()
    try:
        assert probe.set_parameter('outline_tolerance', 0.5).successful
        assert probe.spin_until(lambda: len(probe.received['list']) > before['list']
                                and len(probe.received['markers']) > before['markers'],
                                timeout=10.0)
        rooms = probe.received['list'][-1].rooms
        simplified = seg.room_outlines(0.5)
        for msg, room in zip(rooms, seg.rooms):
            want = [ring for piece in simplified[room.room_id] for ring in piece]
            got = rings_of(msg)
            assert len(got) == len(want)
            assert all(np.allclose(a, b) for a, b in zip(got, want))
            assert msg.area_m2 == pytest.approx(room.area_m2)      # the cells' area, as before
        assert sum(len(m.points) for m in probe.received['markers'][-1].markers) < exact_points
        room = seg.rooms[0]
        cells = np.argwhere(seg.room_map == room.room_id)
        answer = probe.room_at(*seg.grid.cell_centres_xy(cells[len(cells) // 2][None])[0])
        assert answer.found and all(np.allclose(a, b) for a, b in
                                    zip(rings_of(answer.room), rings_of(rooms[0])))
        refused = probe.set_parameter('outline_tolerance', -0.1)
        assert not refused.successful and 'outline_tolerance' in refused.reason
    finally:
        before = probe.counts()
        assert probe.set_parameter('outline_tolerance', 0.0).successful
        assert probe.spin_until(lambda: len(probe.received['list']) > before['list'],
                                timeout=10.0)
    for msg, room in zip(probe.received['list'][-1].rooms, seg.rooms):
        _check_outline(msg, room, seg)                          # exact again


def test_get_room_id_next_to_a_room(session, building):
    """A point just off the room map (against a wall) gets the room beside it."""
    _, seg = building
    probe = session['probe']
    s = seg.grid.voxel_size
    rooms = seg.room_map >= 0
    ring = np.argwhere(~rooms & ndimage.binary_dilation(rooms, np.ones((3, 3), bool)))
    x, y = seg.grid.cell_centres_xy(ring[len(ring) // 2][None])[0]
    beside = int(seg.room_map_within(1.5 * s)[tuple(ring[len(ring) // 2])])
    answer = probe.room_at(x, y)
    assert answer.found and answer.room_id == beside, answer.message
    refused = probe.set_parameter('query_tolerance', -0.1)
    assert not refused.successful and 'query_tolerance' in refused.reason
    assert probe.set_parameter('query_tolerance', 0.0).successful
    try:
        answer = probe.room_at(x, y)
        assert not answer.found and 'query_tolerance = 0 m' in answer.message
    finally:
        assert probe.set_parameter('query_tolerance', 0.3).successful
    assert probe.room_at(x, y).room_id == beside


def test_get_room_map_service(session, building):
    _, seg = building
    answer = session['probe'].call(session['probe'].room_map, GetMap.Request())
    np.testing.assert_array_equal(grid_cells(answer.map),
                                  np.where(seg.room_map < 0, -1, seg.room_map))


def test_newest_cloud_wins_and_services_answer_during_a_run(session, building):
    points, seg = building
    probe = session['probe']
    before = probe.counts()['cloud']
    rng = np.random.default_rng(5)
    subsets = [np.sort(rng.permutation(len(points))[:n]) for n in (len(points) * 3 // 4,
                                                                   len(points) * 2 // 3)]
    for cloud in [points[subsets[0]], points[subsets[1]], points]:  # back to back
        probe.pub.publish(xyz_cloud(cloud))
    def full_cloud_done():
        clouds = probe.received['cloud'][before:]
        return bool(clouds) and clouds[-1].width == len(points) and \
            min(probe.counts().values()) >= before + len(clouds)

    latencies = []
    while not full_cloud_done() and len(latencies) < 400:
        started = time.monotonic()
        answer = probe.room_at(*seg.rooms[0].centroid[:2])
        latencies.append(time.monotonic() - started)
        assert answer.found
    assert probe.spin_until(full_cloud_done)
    probe.spin_until(lambda: False, timeout=2.0)  # nothing else may come
    widths = [m.width for m in probe.received['cloud'][before:]]
    # The newest cloud wins: whichever cloud the worker took first, every cloud that arrived
    # while it ran is replaced by the next, so there are at most two runs, the last on the
    # newest cloud, and no queue (three back-to-back clouds never give three runs).
    assert widths in ([len(subsets[0]), len(points)], [len(subsets[1]), len(points)],
                      [len(points)]), widths
    assert len(latencies) >= 3 and max(latencies) < 1.0, latencies
    _, room_ids, _ = read_labelled_cloud(probe.received['cloud'][-1])
    np.testing.assert_array_equal(room_ids, seg.labels)


def test_parameter_changes(session):
    probe = session['probe']
    refused = probe.set_parameter('voxel_size', -1.0)
    assert not refused.successful and 'voxel_size' in refused.reason
    refused = probe.set_parameter('voxel_size', 0.01)  # in the closed ROS range, not (0.01, 5]
    assert not refused.successful and '(0.01, 5]' in refused.reason
    before = probe.counts()['cloud']
    accepted = probe.set_parameter('voxel_size', 0.25)
    assert accepted.successful, accepted.reason
    assert probe.spin_until(lambda: min(probe.counts().values()) > before), \
        f'no new result after a valid parameter change: {probe.counts()}'
    assert probe.received['pf_map'][-1].info.resolution == pytest.approx(0.25)
    assert probe.set_parameter('voxel_size', SegmentationParams().voxel_size).successful
    assert probe.spin_until(lambda: min(probe.counts().values()) > before + 1)
    assert probe.received['pf_map'][-1].info.resolution == pytest.approx(
        SegmentationParams().voxel_size)


def test_min_interval_spaces_segmentations(session, building):
    points, _ = building
    probe = session['probe']
    refused = probe.set_parameter('input_qos_depth', 3.0)
    assert not refused.successful and 'read-only' in refused.reason
    refused = probe.set_parameter('min_interval_s', -1.0)
    assert not refused.successful and 'min_interval_s' in refused.reason
    assert probe.set_parameter('min_interval_s', 6.0).successful
    try:
        published, done = [], []
        for _ in range(2):
            before = min(probe.counts().values())
            published.append(time.monotonic())
            probe.pub.publish(xyz_cloud(points))
            assert probe.spin_until(lambda b=before: min(probe.counts().values()) > b)
            done.append(time.monotonic())
        # The second run may start only 6 s after the first one started, and the first one
        # started after its cloud was published; this bound holds however slow a run is.
        assert done[1] - published[0] >= 6.0, (published, done)
    finally:
        assert probe.set_parameter('min_interval_s', 0.0).successful


def malformed_clouds(points: np.ndarray) -> dict[str, PointCloud2]:
    good = points[:2000]
    no_z = xyz_cloud(good)
    no_z.fields = no_z.fields[:2]
    short_step = xyz_cloud(good)
    short_step.point_step, short_step.row_step = 8, 8 * len(good)
    wrong_length = xyz_cloud(good)
    wrong_length.width = len(good) + 7
    wrong_length.row_step = wrong_length.point_step * wrong_length.width
    all_nan = xyz_cloud(np.full((500, 3), np.nan))
    empty = xyz_cloud(good[:0])
    zero = xyz_cloud(good[:0])
    zero.height = 0
    return {'no z': no_z, 'point_step too small': short_step, 'data length': wrong_length,
            'all NaN': all_nan, 'empty': empty, '0 x 0': zero}


def test_malformed_clouds_are_rejected_and_the_node_survives(session, building):
    points, seg = building
    probe = session['probe']
    before = probe.counts()
    expected_room = probe.room_at(*seg.rooms[0].centroid[:2])
    def rejections() -> int:
        return session['log'].read_text().count('cloud rejected')

    for name, msg in malformed_clouds(points).items():
        target = rejections() + 1
        probe.pub.publish(msg)
        assert probe.spin_until(lambda t=target: rejections() >= t, timeout=20.0), \
            f'{name}: no error logged\n{session["log"].read_text()[-3000:]}'
        answer = probe.room_at(*seg.rooms[0].centroid[:2])
        assert answer.room_id == expected_room.room_id, name
    probe.spin_until(lambda: False, timeout=1.0)
    assert probe.counts() == before, 'a rejected cloud published something'
    assert session['proc'].poll() is None, 'the node died'
    log = session['log'].read_text()
    assert 'no z field' in log and 'Traceback' not in log


def served(probe: Probe, n_points: int, since: dict, timeout: float = 60.0,
           stamp: int | None = None) -> bool:
    """Spin until every output came again since ``since``, for a cloud of ``n_points``.

    A re-segmentation of an older cloud (after a parameter change) may be published first;
    ``stamp`` (the cloud's header.stamp.sec) tells clouds of one size apart.
    """
    def done() -> bool:
        cloud, rooms = probe.received['cloud'][-1], probe.received['list'][-1]
        return (all(probe.counts()[n] > since[n] for n in since) and cloud.width == n_points
                and rooms.header.stamp == cloud.header.stamp
                and (stamp is None or cloud.header.stamp.sec == stamp))
    return probe.spin_until(done, timeout=timeout)


def serve_building_again(probe: Probe, points: np.ndarray, log: Path) -> None:
    """Publish the session's building and wait until the node serves it again.

    The building is sent with a stamp of its own, so a re-segmentation of the cloud before
    it (after a parameter change) is not taken for it, and sent again if that one came last.
    Its rooms are numbered afresh (``stable_room_ids`` off for it), as the library numbers
    them, not carried over from the cloud served before it.
    """
    assert probe.set_parameter('stable_room_ids', False).successful
    try:
        _serve_building_again(probe, points, log)
    finally:
        assert probe.set_parameter('stable_room_ids', True).successful


def _serve_building_again(probe: Probe, points: np.ndarray, log: Path) -> None:
    for _ in range(2):
        before = probe.counts()
        probe.pub.publish(xyz_cloud(points, stamp=4321))
        assert served(probe, len(points), before, stamp=4321), log.read_text()[-3000:]
        probe.spin_until(lambda: False, timeout=1.0)  # a run still going would land here
        if probe.received['cloud'][-1].header.stamp.sec == 4321:
            return
    raise AssertionError('the node does not serve the building again')


def test_a_growing_map_keeps_its_room_ids(session, building):
    """stable_room_ids: after the building, its east part (a map cut back), then all of it."""
    points, seg = building
    probe, log = session['probe'], session['log']
    east = points[points[:, 0] > 7.5]
    # what the library gives: each result renumbered from the one before (core.room_ids)
    fresh = segment_storeys(east)
    first = carry_room_ids(BuildingSegmentation([seg]), fresh)
    whole = carry_room_ids(first, segment_storeys(points))
    assert not np.array_equal(first.labels, fresh.labels)  # the ids do move here
    np.testing.assert_array_equal(whole.labels, seg.labels)  # the rooms keep their ids
    try:
        for cloud, expected, stamp in ((east, first, 111), (points, whole, 222)):
            before = probe.counts()
            probe.pub.publish(xyz_cloud(cloud, stamp=stamp))
            assert served(probe, len(cloud), before, stamp=stamp), log.read_text()[-3000:]
            np.testing.assert_array_equal(read_labelled_cloud(probe.received['cloud'][-1])[1],
                                          expected.labels)
            assert [r.room_id for r in probe.received['list'][-1].rooms] == [
                r.room_id for r in expected.rooms]
        room = whole.rooms[0]
        assert probe.room_at(*room.centroid[:2]).room_id == room.room_id
    finally:
        serve_building_again(probe, points, log)
    assert probe.room_at(*seg.rooms[0].centroid[:2]).room_id == seg.rooms[0].room_id


def test_every_storey_of_a_multi_storey_cloud_is_served(session, building):
    points, seg = building
    probe, log = session['probe'], session['log']
    shift = points[:, 2].max() - points[:, 2].min() + 0.3
    stacked = np.vstack([points, points + [0.0, 0.0, shift]])
    n = len(points)
    before = probe.counts()
    probe.pub.publish(xyz_cloud(stacked))
    try:
        assert served(probe, len(stacked), before), log.read_text()[-3000:]
        assert 'on 2 storeys' in log.read_text()
        # rooms/cloud: both storeys labelled, with room ids of their own
        _, room_ids, _ = read_labelled_cloud(probe.received['cloud'][-1])
        lower, upper = room_ids[:n], room_ids[n:]
        assert (lower >= 0).mean() > 0.8 and (upper >= 0).mean() > 0.8
        assert not set(lower[lower >= 0]) & set(upper[upper >= 0])
        # rooms/list: the rooms of both storeys, each with its storey; the upper storey is a
        # copy of the building, so each storey has its rooms, give or take one
        rooms = probe.received['list'][-1].rooms
        by_storey = {k: [r for r in rooms if r.storey == k] for k in (0, 1)}
        assert len(rooms) == len(by_storey[0]) + len(by_storey[1])
        assert all(abs(len(by_storey[k]) - seg.n_rooms) <= 1 for k in (0, 1))
        assert {r.room_id for r in by_storey[1]} == set(upper[upper >= 0])
        assert all((r.centroid.z > shift) == (r.storey == 1) for r in rooms)
        # rooms/get_room_id: z picks the storey
        x, y = seg.rooms[0].centroid[:2]
        z0 = float(points[:, 2].min()) + 1.0
        request = GetRoomId.Request()
        request.point.point.x, request.point.point.y = float(x), float(y)
        answers = []
        for z in (z0, z0 + shift):
            request.point.point.z = z
            answers.append(probe.call(probe.room_id, request))
        assert all(a.found for a in answers), [a.message for a in answers]
        assert [a.room.storey for a in answers] == [0, 1]
        assert answers[0].room_id in set(lower) and answers[1].room_id in set(upper)
        # rooms/room_map: storey 0's; map_storey 1 publishes storey 1's, at its own height
        maps = len(probe.received['room_map'])
        low_map = probe.received['room_map'][-1]
        assert probe.set_parameter('map_storey', 1).successful
        assert probe.spin_until(lambda: len(probe.received['room_map']) > maps, timeout=10.0)
        high_map = probe.received['room_map'][-1]
        assert high_map.info.origin.position.z > low_map.info.origin.position.z + shift - 0.5
        cells = np.asarray(high_map.data, dtype=np.int8)
        assert set(cells[cells >= 0]) <= set(upper[upper >= 0])
        answer = probe.call(probe.room_map, GetMap.Request())
        assert answer.map.info.origin.position.z == high_map.info.origin.position.z
        # storey = 1 segments the upper storey alone
        before = probe.counts()
        assert probe.set_parameter('storey', 1).successful
        assert served(probe, len(stacked), before), log.read_text()[-3000:]
        _, room_ids, _ = read_labelled_cloud(probe.received['cloud'][-1])
        assert (room_ids[:n] == -1).all() and (room_ids[n:] >= 0).mean() > 0.8
        assert abs(len(probe.received['list'][-1].rooms) - seg.n_rooms) <= 1
    finally:
        assert probe.set_parameter('map_storey', 0).successful
        assert probe.set_parameter('storey', -1).successful
        refused = probe.set_parameter('storey', -2)
        assert not refused.successful and 'storey' in refused.reason
        serve_building_again(probe, points, log)
    assert probe.room_at(*seg.rooms[0].centroid[:2]).room_id == seg.rooms[0].room_id
    assert session['proc'].poll() is None


def test_a_cloud_on_its_side_gets_the_up_axis_fix(session, building):
    """A y-up cloud read as z-up: segmented with a warning that names the fix, which works."""
    points, seg = building
    probe, log = session['probe'], session['log']
    y_up = np.column_stack([points[:, 0], points[:, 2], -points[:, 1]])

    def warnings() -> list[str]:
        return [line for line in log.read_text().splitlines()
                if 'the cloud may lie on its side' in line]

    # the building on its side: its end walls look like floors, so it is cut into two
    # "storeys"; each is segmented and its warning logged
    target = len(warnings()) + 1
    before = probe.counts()
    probe.pub.publish(xyz_cloud(y_up))
    try:
        assert served(probe, len(y_up), before), log.read_text()[-3000:]
        assert probe.spin_until(lambda: len(warnings()) >= target, timeout=10.0)
        assert '[WARN]' in warnings()[-1] and "up_axis 'y'" in warnings()[-1]
        # the fix: up_axis 'y' re-segments that cloud into the building's rooms
        before = probe.counts()
        assert probe.set_parameter('up_axis', 'y').successful
        assert served(probe, len(y_up), before), log.read_text()[-3000:]
        assert len(probe.received['list'][-1].rooms) == seg.n_rooms
        _, room_ids, _ = read_labelled_cloud(probe.received['cloud'][-1])
        np.testing.assert_array_equal(room_ids, seg.labels)
        # a cloud on its side that is refused says so too: here a storey it does not hold
        before = probe.counts()
        assert probe.set_parameter('up_axis', 'z').successful
        assert served(probe, len(y_up), before), log.read_text()[-3000:]
        mark = f'cloud rejected ({len(y_up)} x 1 points'
        target = log.read_text().count(mark) + 1
        assert probe.set_parameter('storey', 5).successful
        assert probe.spin_until(lambda: log.read_text().count(mark) >= target, timeout=60.0)
        line = [ln for ln in log.read_text().splitlines() if mark in ln][-1]
        assert 'storey=5' in line and "up_axis 'y'" in line
        assert 'the cloud may lie on its side' in line
    finally:
        assert probe.set_parameter('storey', -1).successful
        assert probe.set_parameter('up_axis', 'z').successful
        serve_building_again(probe, points, log)
    assert probe.room_at(*seg.rooms[0].centroid[:2]).room_id == seg.rooms[0].room_id
    assert session['proc'].poll() is None and 'Traceback' not in log.read_text()


def test_a_band_of_walls_is_served_with_rooms(session, building):
    """A cloud cut to 0.1-2.0 m above the floor (a 2D costmap's band): rooms, and answers."""
    points, seg = building
    probe, log = session['probe'], session['log']
    floor = np.percentile(points[:, 2], 1.0)
    band = points[np.abs(points[:, 2] - (floor + 1.05)) < 0.95]
    fresh = segment_rooms(band, SegmentationParams())
    assert abs(fresh.n_rooms - seg.n_rooms) <= 1      # a floor was laid inside the walls
    # stable_room_ids: the band's rooms take the ids of the building's rooms they cover
    (expected,) = carry_room_ids(BuildingSegmentation([seg]),
                                 BuildingSegmentation([fresh])).storeys
    before = probe.counts()
    probe.pub.publish(xyz_cloud(band))
    try:
        assert served(probe, len(band), before), log.read_text()[-3000:]
        _, room_ids, _ = read_labelled_cloud(probe.received['cloud'][-1])
        np.testing.assert_array_equal(room_ids, expected.labels)
        assert len(probe.received['list'][-1].rooms) == expected.n_rooms
        for room in expected.rooms:                # the room map covers the floor
            cells = np.argwhere(expected.room_map == room.room_id)
            x, y = expected.grid.cell_centres_xy(cells[len(cells) // 2][None])[0]
            assert probe.room_at(x, y).room_id == room.room_id
        assert 'few surfaces face up' in log.read_text() or \
            'the cloud may lie on its side' in log.read_text()
    finally:
        serve_building_again(probe, points, log)
    assert session['proc'].poll() is None and 'Traceback' not in log.read_text()


def test_node_loads_the_shipped_config(ros_env):
    """config/room_segmentation.yaml sets every parameter; the node starts with it."""
    from rcl_interfaces.srv import GetParameters
    import yaml

    config = Path(__file__).resolve().parents[1] / 'config' / 'room_segmentation.yaml'
    values = yaml.safe_load(config.read_text())['room_segmentation_node']['ros__parameters']
    with node_on_own_domain(ros_env, config, 50, 'config_probe') as (node, executor, outcome):
        client = node.create_client(GetParameters, '/room_segmentation_node/get_parameters')
        assert client.wait_for_service(timeout_sec=TIMEOUT)
        names = sorted(values)
        future = client.call_async(GetParameters.Request(names=names))
        executor.spin_until_future_complete(future, timeout_sec=10.0)
        for name, value in zip(names, future.result().values):
            assert rclpy.parameter.parameter_value_to_python(value) == values[name], name
    assert outcome['returncode'] == 0, outcome['out']
    assert 'Traceback' not in outcome['out']


@pytest.mark.parametrize('text, message', [
    ('voxel_size: -1.0', 'voxel_size out of range'),
    ('voxel_size: 5.0\n    superpixel_size: 0.0', 'superpixel_size'),
    ("up_axis: 'x'", "up_axis must be one of 'z', 'y', got 'x'"),
    ("clustering: 'kmeans'", "clustering must be one of 'paper', 'persistence'"),
])
def test_bad_params_file_exits_with_one_line(ros_env, tmp_path, text, message):
    params_file = tmp_path / 'bad.yaml'
    params_file.write_text(f'room_segmentation_node:\n  ros__parameters:\n    {text}\n')
    proc = subprocess.run(
        node_command(params_file),
        env=dict(ros_env, ROS_DOMAIN_ID=str((int(ros_env['ROS_DOMAIN_ID']) + 50) % 101)),
        capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], proc.stderr


def test_best_effort_volatile_input(ros_env, building, tmp_path):
    """input_qos_* select the subscription's QoS: a best-effort, volatile map publisher."""
    points, seg = building
    params_file = tmp_path / 'best_effort.yaml'
    params_file.write_text('room_segmentation_node:\n  ros__parameters:\n'
                           "    input_qos_reliability: 'best_effort'\n"
                           "    input_qos_durability: 'volatile'\n    min_interval_s: 0.0\n")
    with node_on_own_domain(ros_env, params_file, 25, 'best_effort_probe') as (
            node, executor, outcome):
        pub = node.create_publisher(PointCloud2, 'cloud_in', QoSProfile(
            depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.VOLATILE))
        received = []
        node.create_subscription(PointCloud2, 'rooms/cloud', received.append, LATCHED)
        end = time.monotonic() + TIMEOUT
        while pub.get_subscription_count() == 0 and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        assert pub.get_subscription_count() == 1, 'the node did not subscribe'
        cloud, next_publish = xyz_cloud(points), 0.0
        while not received and time.monotonic() < end:  # best effort: publish until heard
            if time.monotonic() > next_publish:
                pub.publish(cloud)
                next_publish = time.monotonic() + 1.0
            executor.spin_once(timeout_sec=0.05)
        assert received, 'no result for a best-effort cloud'
        np.testing.assert_array_equal(read_labelled_cloud(received[0])[1], seg.labels)
    assert outcome['returncode'] == 0 and 'best_effort, volatile' in outcome['out'], outcome['out']


def test_ctrl_c_during_a_segmentation_stops_it_cleanly(ros_env, tmp_path):
    """SIGINT while a large cloud is segmented: the worker stops at the end of its stage.

    The node exits with status 0 well before the segmentation would have ended, logs no error
    (no publish on a context already shut down) and publishes nothing for that cloud.
    """
    points, _ = make_demo_building(seed=0, n_points=1_500_000)
    params_file = tmp_path / 'interrupted.yaml'
    params_file.write_text('room_segmentation_node:\n  ros__parameters:\n'
                           '    min_interval_s: 0.0\n')
    debug = ('--log-level', 'room_segmentation_node:=debug')  # a line per pipeline stage
    with node_on_own_domain(ros_env, params_file, 75, 'interrupt_probe', debug) as (
            node, executor, outcome):
        pub = node.create_publisher(PointCloud2, 'cloud_in', LATCHED)
        received = []
        node.create_subscription(PointCloud2, 'rooms/cloud', received.append, LATCHED)
        end = time.monotonic() + TIMEOUT
        while pub.get_subscription_count() == 0 and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        pub.publish(xyz_cloud(points))
        while 'voxelization:' not in outcome['log'].read_text() and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        assert 'voxelization:' in outcome['log'].read_text(), 'the segmentation never began'
        outcome['proc'].send_signal(signal.SIGINT)
        outcome['interrupted'] = time.monotonic()
        outcome['proc'].wait(timeout=30)
        waited = time.monotonic() - outcome['interrupted']
        executor.spin_once(timeout_sec=0.2)
        assert not received
    out = outcome['out']
    assert outcome['returncode'] == 0, out
    assert waited < 5.0, f'{waited:.1f} s to stop\n{out}'
    assert 'ERROR' not in out and 'Traceback' not in out and 'terminate' not in out, out
    assert 'labeling:' not in out and 'segmented ' not in out, out  # stopped, not finished
