"""The ``room_segmentation_node``: PointCloud2 in; labelled cloud, maps, rooms and services out.

The node only converts and schedules; the segmentation is
:func:`room_segmentation.core.segment_storeys` (every storey of a cloud, each alone). See
docs/ros.md for topics, services and parameters.

Threads: the rclpy executor (subscription, services, parameter callbacks) and one worker thread
that runs the pipeline, so services are answered while a segmentation runs. A cloud that arrives
while the worker is busy (or within ``min_interval_s`` of the last start) replaces any cloud
already waiting: only the newest is kept. At shutdown (Ctrl-C, or the context shut down) the
worker stops at the end of the pipeline stage it is in, publishes nothing and logs nothing.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import threading
import time
from typing import Any

import numpy as np
from rclpy.node import Node

from room_segmentation.core import (
    BuildingSegmentation,
    SegmentationError,
    SegmentationParams,
    segment_storeys,
)
from room_segmentation.core.pipeline import check_up_axis
from room_segmentation.core.result import map_value_at
from room_segmentation.core.room_ids import carry_room_ids
from room_segmentation.io.axes import to_z_up
from room_segmentation.ros import conversions
from room_segmentation.ros.msg_types import rclpy_types
from room_segmentation.ros.parameters import NODE_PARAMETERS, check, declarations
from room_segmentation.ros.pointcloud2 import CloudFormatError, cloud_to_xyz, labelled_cloud

NODE_NAME = 'room_segmentation_node'
SHUTDOWN_WAIT_S = 5.0
"""Longest wait [s] at shutdown for a segmentation in progress to end."""


class _ShutdownError(Exception):
    """Raised in the worker, at the end of a pipeline stage, once the node shuts down."""


@dataclass
class _Result:
    """The last good segmentation and the messages published for it."""

    building: BuildingSegmentation
    header: Any
    up_axis: str
    rooms: dict
    map_storey: int = 0
    """The storey whose 2D maps are published (``map_storey`` or the nearest segmented one)."""
    room_map: Any = None
    query_maps: dict = field(default_factory=dict)
    """storey -> (query_tolerance [m], that storey's ``room_map_within`` of it), made on first
    use by rooms/get_room_id."""


class _LatestCloud:
    """A one-slot mailbox: :meth:`put` replaces the waiting cloud, :meth:`take` blocks.

    ``take`` also enforces ``min_interval`` [s] between the starts of two jobs.
    """

    def __init__(self) -> None:
        self._cond = threading.Condition()
        self._waiting: Any = None
        self._closed = False
        self._last_start = -float('inf')
        self.replaced = 0

    def put(self, job: Any) -> bool:
        """Make ``job`` the waiting one; True when it replaced an older waiting job."""
        with self._cond:
            replaced = self._waiting is not None
            self.replaced += replaced
            self._waiting = job
            self._cond.notify_all()
            return replaced

    def has_waiting(self) -> bool:
        with self._cond:
            return self._waiting is not None

    @property
    def closed(self) -> bool:
        return self._closed

    def close(self) -> None:
        with self._cond:
            self._closed = True
            self._cond.notify_all()

    def take(self, min_interval: Any) -> Any:
        """The newest job once ``min_interval()`` [s] has passed since the last; None = closed."""
        with self._cond:
            while True:
                if self._closed:
                    return None
                if self._waiting is None:
                    self._cond.wait()
                    continue
                delay = self._last_start + min_interval() - time.monotonic()
                if delay > 0.0:
                    self._cond.wait(delay)
                    continue
                job, self._waiting = self._waiting, None
                self._last_start = time.monotonic()
                return job


class RoomSegmentationNode(Node):
    """Segments the clouds on ``cloud_in`` into rooms and publishes and serves the result."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        try:
            from room_segmentation_interfaces.msg import (
                OutlineRing,
                Room,
                RoomArray,
                RoomConnection,
            )
        except ImportError as exc:
            raise ImportError(f'{exc}: build the interface package (scripts/build_interfaces.sh'
                              ' VENV_DIR, or colcon, see docs/ros.md)') from None

        self._room_cls, self._room_array_cls, self._ring_cls = Room, RoomArray, OutlineRing
        self._connection_cls = RoomConnection
        self._types = rclpy_types()
        for name, default, desc in declarations():
            self.declare_parameter(name, default, desc)
        self._params = self._initial_params()
        self._node_values = {name: self.get_parameter(name).value for name in NODE_PARAMETERS}
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self._result: _Result | None = None
        self._publish_lock = threading.Lock()  # the worker and parameter changes both publish
        self._last_cloud: Any = None
        self._mailbox = _LatestCloud()
        self._make_interfaces()
        self._worker = threading.Thread(target=self._work, name='segmentation', daemon=True)
        self._worker.start()
        self.get_logger().info(
            f'waiting for clouds on {self._sub.topic_name} '
            f'({self._node_values["input_qos_reliability"]}, '
            f'{self._node_values["input_qos_durability"]})')

    # --- set-up ---------------------------------------------------------------------------
    def _initial_params(self) -> SegmentationParams:
        values = {name: self.get_parameter(name).value for name in SegmentationParams.names()}
        for name, spec in NODE_PARAMETERS.items():
            reason = check(spec.constraint, name, self.get_parameter(name).value)
            if reason:
                raise ValueError(reason)
        return SegmentationParams.from_mapping(values)

    def _make_interfaces(self) -> None:
        from nav_msgs.msg import OccupancyGrid
        from nav_msgs.srv import GetMap
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import PointCloud2
        from visualization_msgs.msg import MarkerArray

        from room_segmentation_interfaces.srv import GetRoomId

        v = self._node_values
        qos_in = QoSProfile(
            depth=int(v['input_qos_depth']),
            reliability=(ReliabilityPolicy.BEST_EFFORT if v['input_qos_reliability']
                         == 'best_effort' else ReliabilityPolicy.RELIABLE),
            durability=(DurabilityPolicy.TRANSIENT_LOCAL if v['input_qos_durability']
                        == 'transient_local' else DurabilityPolicy.VOLATILE))
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._sub = self.create_subscription(PointCloud2, 'cloud_in', self._on_cloud, qos_in)
        self._pub_cloud = self.create_publisher(PointCloud2, 'rooms/cloud', latched)
        self._pub_pf = self.create_publisher(OccupancyGrid, 'rooms/pf_map', latched)
        self._pub_room_map = self.create_publisher(OccupancyGrid, 'rooms/room_map', latched)
        self._pub_markers = self.create_publisher(MarkerArray, 'rooms/markers', latched)
        self._pub_rooms = self.create_publisher(self._room_array_cls, 'rooms/list', latched)
        self.create_service(GetRoomId, 'rooms/get_room_id', self._get_room_id)
        self.create_service(GetMap, 'rooms/get_room_map', self._get_room_map)

    # --- parameters -----------------------------------------------------------------------
    def _on_set_parameters(self, changes: list) -> Any:
        from rcl_interfaces.msg import SetParametersResult

        algorithm, node = {}, {}
        for p in changes:
            if p.name in NODE_PARAMETERS:
                reason = check(NODE_PARAMETERS[p.name].constraint, p.name, p.value)
                if reason:
                    return SetParametersResult(successful=False, reason=reason)
                node[p.name] = p.value
            elif p.name in SegmentationParams.names():
                algorithm[p.name] = p.value
        try:
            params = self._params.replace(**algorithm)
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self._params = params
        self._node_values.update(node)
        changed = sorted(algorithm) + (['up_axis'] if 'up_axis' in node else [])
        if changed and self._last_cloud is not None and not self._mailbox.has_waiting():
            self.get_logger().info(
                f'parameters changed ({", ".join(changed)}): re-segmenting the last cloud')
            self._mailbox.put(self._last_cloud)
        elif self._result is not None:
            with self._publish_lock:
                if 'map_storey' in node:
                    self._publish_maps(self._result, int(node['map_storey']))
                if 'outline_tolerance' in node:
                    self._publish_rooms(self._result)
        return SetParametersResult(successful=True)

    # --- input and worker -----------------------------------------------------------------
    def _on_cloud(self, msg: Any) -> None:
        if self._mailbox.put(msg):
            self.get_logger().debug(
                f'a newer cloud replaced the waiting one ({self._mailbox.replaced} so far)')

    def _work(self) -> None:
        while True:
            msg = self._mailbox.take(lambda: float(self._node_values['min_interval_s']))
            if msg is None:
                return
            try:
                self._segment_and_publish(msg)
            except _ShutdownError:
                return
            except Exception as exc:  # noqa: BLE001 -- the node never dies on input
                if self._shutting_down():  # e.g. a publisher of the context already gone
                    return
                self.get_logger().error(
                    f'segmentation failed ({type(exc).__name__}: {exc}); keeping the previous'
                    ' result')

    def _shutting_down(self) -> bool:
        return self._mailbox.closed or not self.context.ok()

    def _stage_done(self, line: str) -> None:
        """The pipeline's progress callback: a debug line per stage, or stop at shutdown."""
        if self._shutting_down():
            raise _ShutdownError
        self.get_logger().debug(line)

    def _segment_and_publish(self, msg: Any) -> None:
        params, up_axis = self._params, str(self._node_values['up_axis'])
        started = time.monotonic()
        points_z_up = np.zeros((0, 3))
        try:
            points = cloud_to_xyz(msg)
            if len(points) == 0:
                raise CloudFormatError('cloud has no finite point')
            self._last_cloud = msg  # re-segmented when an algorithm parameter changes
            points_z_up = to_z_up(points, up_axis)
            building = segment_storeys(points_z_up, params, self._stage_done)
            previous = self._result
            if (self._node_values['stable_room_ids'] and previous is not None
                    and previous.up_axis == up_axis
                    and previous.header.frame_id == msg.header.frame_id):
                building = carry_room_ids(previous.building, building)
        except ValueError as exc:  # CloudFormatError, SegmentationError, bad parameters
            if self._shutting_down():
                return
            hint = ''
            if isinstance(exc, SegmentationError) and len(points_z_up) >= params.min_points:
                line = check_up_axis(points_z_up, params)  # refused as on its side?
                hint = f' ({line})' if line else ''
            self.get_logger().error(
                f'cloud rejected ({msg.width} x {msg.height} points, frame'
                f' {msg.header.frame_id!r}): {exc}{hint}; keeping the previous result')
            return
        if self._shutting_down():  # the publishers are gone or going
            return
        result = self._publish(msg.header, points, building, up_axis)
        for k, reason in building.errors.items():
            self.get_logger().warning(f'storey {k} of {len(building.storeys)} not segmented:'
                                      f' {reason}')
        for line in building.warnings:
            self.get_logger().warning(line)
        storeys = ''
        if len(building.storeys) > 1:
            storeys = (f' on {len(building.storeys)} storeys (rooms/pf_map and rooms/room_map:'
                       f' storey {result.map_storey})')
        self.get_logger().info(
            f'segmented {len(points)} points into {building.n_rooms} rooms{storeys} in'
            f' {time.monotonic() - started:.2f} s')

    def _publish(self, header: Any, points: np.ndarray, building: BuildingSegmentation,
                 up_axis: str) -> _Result:
        t = self._types
        if building.rooms and (max(r.room_id for r in building.rooms)
                               > conversions.ROOM_ID_OVERFLOW - 1):
            self.get_logger().warning(
                f'room ids above {conversions.ROOM_ID_OVERFLOW - 1} are stored as'
                f' {conversions.ROOM_ID_OVERFLOW} in rooms/room_map; use rooms/cloud or'
                ' rooms/get_room_id for exact ids')
        result = _Result(building, header, up_axis, {})
        labels = building.labels
        rgb = conversions.point_colours(labels)
        with self._publish_lock:
            self._pub_cloud.publish(labelled_cloud(t, header, points, labels, rgb))
            self._publish_maps(result, int(self._node_values['map_storey']))
            self._publish_rooms(result)
            self._result = result
        return result

    def _publish_rooms(self, result: _Result) -> None:
        """rooms/list and rooms/markers of ``result``, outlines within ``outline_tolerance``.

        The Room messages are also those that rooms/get_room_id answers with.
        """
        tolerance = float(self._node_values['outline_tolerance'])
        rooms = conversions.room_messages(self._room_cls, self._types.Point, result.building,
                                          result.up_axis, self._ring_cls, tolerance)
        result.rooms = {r.room_id: r for r in rooms}
        self._pub_rooms.publish(conversions.room_array(
            self._room_array_cls, result.header, result.building, rooms, self._connection_cls,
            self._types.Point, result.up_axis))
        if self._node_values['publish_markers']:
            self._pub_markers.publish(conversions.room_markers(
                result.header, result.building, result.up_axis, tolerance))

    def _publish_maps(self, result: _Result, map_storey: int) -> None:
        """Publish rooms/pf_map and rooms/room_map of storey ``map_storey`` (or the nearest)."""
        result.map_storey, pf_map, result.room_map = conversions.storey_maps(
            self._types, result.header, result.building, map_storey, result.up_axis)
        self._pub_pf.publish(pf_map)
        self._pub_room_map.publish(result.room_map)

    # --- services -------------------------------------------------------------------------
    def _get_room_id(self, request: Any, response: Any) -> Any:
        response.found, response.room_id = False, -1
        result = self._result
        if result is None:
            response.message = ('no segmentation yet: waiting for a cloud on'
                                f' {self._sub.topic_name}')
            return response
        response.map_header = result.header
        frame, map_frame = request.point.header.frame_id, result.header.frame_id
        if frame and frame != map_frame:
            response.message = (f'point is in frame {frame!r} but the rooms are in frame'
                                f' {map_frame!r}; transform it first (this node does no tf'
                                ' lookup)')
            return response
        p = request.point.point
        xyz = to_z_up(np.array([[p.x, p.y, p.z]]), result.up_axis)
        building = result.building
        storey = building.storey_of_height(xyz[0, 2])
        seg = building.storeys[storey]
        if seg is None:
            response.message = (f'point is on storey {storey}, which was not segmented'
                                f' ({building.errors.get(storey, "")})')
            return response
        ij = seg.grid.cell_of_xy(xyz[:, :2])[0]
        nx, ny = seg.room_map.shape
        if not (0 <= ij[0] < nx and 0 <= ij[1] < ny):
            response.message = 'point is outside the segmented map'
            return response
        tolerance = float(self._node_values['query_tolerance'])
        cached = result.query_maps.get(storey)
        if cached is None or cached[0] != tolerance:  # made on first use
            cached = result.query_maps[storey] = (tolerance, seg.room_map_within(tolerance))
        room_id = int(map_value_at(cached[1], seg.grid, xyz[:, :2])[0])
        if room_id < 0:
            response.message = ('point is inside the map but in no room (none within'
                                f' query_tolerance = {tolerance:g} m)')
            return response
        response.found, response.room_id = True, room_id
        response.room = result.rooms.get(room_id, response.room)
        return response

    def _get_room_map(self, request: Any, response: Any) -> Any:
        result = self._result
        if result is None:
            self.get_logger().warning('rooms/get_room_map called before the first result:'
                                      ' returning an empty map')
            return response
        response.map = result.room_map
        return response

    def destroy_node(self) -> None:
        self._mailbox.close()
        # a segmentation still running publishes nothing once the mailbox is closed; let it
        # end before the publishers and the context go (a worker left inside native code at
        # interpreter exit aborts the process), but do not hold a Ctrl-C for long
        self._worker.join(timeout=SHUTDOWN_WAIT_S)
        super().destroy_node()


def main(argv: list[str] | None = None) -> int:
    """Run the node until Ctrl-C; returns the process exit status."""
    import sys

    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import ExternalShutdownException

    try:
        rclpy.init(args=argv)
    except Exception as exc:  # noqa: BLE001 -- bad --ros-args: one line, no traceback
        print(f'{NODE_NAME}: error: cannot start ROS: {exc}', file=sys.stderr)
        return 2
    try:
        node = RoomSegmentationNode()
    except (ParameterException, ValueError, ImportError) as exc:
        print(f'{NODE_NAME}: error: {exc}', file=sys.stderr)
        rclpy.try_shutdown()
        return 1
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
