"""``room-segmentation bag`` and ``room-segmentation replay``: rosbags in, rooms out.

``bag`` needs no ROS installation: it reads rosbag2 (sqlite3 or mcap) and ROS 1 ``.bag`` files
with the ``rosbags`` library, segments the last (or every Nth) PointCloud2 on a topic and
writes ``/rooms/cloud``, ``/rooms/pf_map``, ``/rooms/room_map`` and ``/rooms/list`` (the
messages the node publishes, same encodings, see :mod:`.conversions`; the list when the
interface definitions are found) into a new rosbag2 that RViz
(``ros2 bag play``) or Foxglove can open. The output is written in a temporary folder next to
it and moved into place only when complete.

``replay`` publishes the clouds of a bag onto a live topic with rclpy (recorded timing scaled by
``--rate``), so the node runs against a recorded map.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import shutil
import sys
import tempfile
import time
from typing import Any, Iterator

import numpy as np

from room_segmentation.core import SegmentationParams, segment_storeys
from room_segmentation.core.result import OUTLINE_TOLERANCE
from room_segmentation.core.room_ids import carry_room_ids
from room_segmentation.io.axes import UP_AXES, to_z_up
from room_segmentation.ros import conversions
from room_segmentation.ros.msg_types import MsgTypes, rosbags_types
from room_segmentation.ros.pointcloud2 import CloudFormatError, cloud_to_xyz, labelled_cloud

POINTCLOUD2 = 'sensor_msgs/msg/PointCloud2'
OCCUPANCY_GRID = 'nav_msgs/msg/OccupancyGrid'
ROOM_ARRAY = 'room_segmentation_interfaces/msg/RoomArray'
OUTPUT_TOPICS = {'/rooms/cloud': POINTCLOUD2, '/rooms/pf_map': OCCUPANCY_GRID,
                 '/rooms/room_map': OCCUPANCY_GRID, '/rooms/list': ROOM_ARRAY}
"""Topic -> message type of the output bag; ``/rooms/list`` only when the definitions of
room_segmentation_interfaces are found (:func:`interface_definitions`)."""
INTERFACE_MESSAGES = ('Room', 'RoomArray', 'OutlineRing', 'RoomConnection')
"""The messages of room_segmentation_interfaces the bag tool writes, in the order
:func:`segmentation_messages` takes their classes (``room_types``)."""
STORAGES = ('sqlite3', 'mcap')


class BagError(Exception):
    """A problem with a bag or the arguments; the message is one line for the user."""


# --- argument parsers ------------------------------------------------------------------------
def configure_bag_parser(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the arguments of ``room-segmentation bag`` to ``parser``."""
    parser.description = ('Segment the last (or every Nth) PointCloud2 on --topic of a rosbag2'
                          ' (sqlite3, mcap) or ROS 1 bag and write the labelled cloud, PF map'
                          ' and room map into a new rosbag2.')
    parser.add_argument('in_bag', metavar='IN_BAG',
                        help='rosbag2 folder or ROS 1 .bag file')
    parser.add_argument('--topic', required=True, help='PointCloud2 topic, e.g. /map')
    parser.add_argument('--output', '-o', metavar='OUT_BAG',
                        help='output rosbag2 folder (default: IN_BAG name + _rooms); must not'
                             ' exist')
    parser.add_argument('--every', type=int, metavar='N',
                        help='segment clouds 0, N, 2N, ... instead of only the last')
    parser.add_argument('--storage', choices=STORAGES,
                        help='output storage (default: that of a rosbag2 input, else sqlite3)')
    parser.add_argument('--config', metavar='PARAMS.yaml',
                        help='parameter file (flat or ROS params-file layout)')
    parser.add_argument('--up', choices=UP_AXES, default='z',
                        help='axis of the cloud frame that points up (default z)')
    parser.add_argument('--map-storey', type=int, default=0, metavar='K',
                        help='a cloud of several storeys: write the PF map and room map of'
                             ' storey K (0 = lowest, the default; the nearest segmented one'
                             ' when K is not there); the labelled cloud holds every storey')
    parser.add_argument('--outline-tolerance', type=float, default=0.0, metavar='M',
                        help='simplify the room outlines of /rooms/list within M metres,'
                             ' neighbouring rooms sharing their edges (default 0: the room'
                             " map's cell edges), as the node's outline_tolerance")
    parser.add_argument('--fresh-room-ids', action='store_true',
                        help='number the rooms of each cloud 0, 1, ... afresh (default: each'
                             " cloud's rooms keep the ids of the rooms they overlap in the"
                             " cloud before, as the node's stable_room_ids)")
    return parser


def configure_replay_parser(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the arguments of ``room-segmentation replay`` to ``parser``."""
    parser.description = ('Publish the PointCloud2 messages on --topic of a bag onto a live ROS 2'
                          ' topic (reliable, transient_local), keeping the recorded timing.')
    parser.add_argument('in_bag', metavar='IN_BAG',
                        help='rosbag2 folder or ROS 1 .bag file')
    parser.add_argument('--topic', required=True, help='PointCloud2 topic in the bag')
    parser.add_argument('--publish-topic', metavar='TOPIC',
                        help='live topic to publish on (default: --topic); e.g. cloud_in')
    parser.add_argument('--rate', type=float, default=1.0, metavar='R',
                        help='playback speed factor; 0 = as fast as possible (default 1)')
    parser.add_argument('--wait-subscriber', type=float, default=0.0, metavar='S',
                        help='wait up to S seconds for a subscriber before the first cloud'
                             ' (default 0)')
    parser.add_argument('--hold', type=float, default=2.0, metavar='S',
                        help='seconds to keep the last cloud available to late subscribers'
                             ' (default 2)')
    return parser


# --- reading ---------------------------------------------------------------------------------
def _typestore() -> Any:
    """The ROS 2 Jazzy type store, with room_segmentation_interfaces when it is found.

    Made once per command and passed on: it reads and registers the interface definitions.
    """
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    definitions = interface_definitions()
    if definitions is not None:
        types: dict = {}
        for name, text in definitions.items():
            types.update(get_types_from_msg(text, name))
        store.register(types)
    return store


def interface_definitions() -> dict[str, str] | None:
    """``msgtype -> .msg text`` of room_segmentation_interfaces, or None when not found.

    Read where the package is installed (``share/room_segmentation_interfaces/msg`` under
    each ``AMENT_PREFIX_PATH`` entry or this interpreter's prefix, as rosidl installs it) or
    from this repository's folder, so the bag tool needs no ROS runtime to write
    ``/rooms/list``.
    """
    roots = [Path(p) / 'share' for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)
             if p] + [Path(sys.prefix) / 'share', Path(__file__).resolve().parents[2]]
    for root in roots:
        folder = root / 'room_segmentation_interfaces' / 'msg'
        files = {n: folder / f'{n}.msg' for n in INTERFACE_MESSAGES}
        if all(f.is_file() for f in files.values()):
            return {f'room_segmentation_interfaces/msg/{n}': f.read_text()
                    for n, f in files.items()}
    return None


def _open_reader(path: Path, store: Any) -> Any:
    from rosbags.highlevel import AnyReader, AnyReaderError

    if not path.exists():
        raise BagError(f'{path}: no such file or folder')
    reader = AnyReader([path], default_typestore=store)
    try:
        reader.open()
    except (AnyReaderError, OSError, ValueError) as exc:
        raise BagError(f'{path}: cannot read as a rosbag2 folder or ROS 1 bag: {exc}') from None
    return reader


def _connections(reader: Any, topic: str) -> list:
    conns = [c for c in reader.connections if c.topic == topic]
    if not conns:
        topics = ', '.join(sorted({c.topic for c in reader.connections})) or 'none'
        raise BagError(f'topic {topic} is not in the bag (topics: {topics})')
    wrong = [c.msgtype for c in conns if c.msgtype != POINTCLOUD2]
    if wrong:
        raise BagError(f'topic {topic} has type {wrong[0]}, expected {POINTCLOUD2}')
    return conns


def selected_indices(count: int, every: int | None) -> list[int]:
    """Clouds to segment among ``count``: the last one, or 0, N, 2N, ... for ``every = N``."""
    if count == 0:
        return []
    if every is None:
        return [count - 1]
    return list(range(0, count, every))


def iter_clouds(reader: Any, topic: str, indices: list[int] | None = None
                ) -> Iterator[tuple[int, int, Any]]:
    """``(index, timestamp [ns], message)`` of the clouds on ``topic`` (all, or ``indices``)."""
    wanted = None if indices is None else set(indices)
    connections = _connections(reader, topic)
    for k, (conn, stamp, raw) in enumerate(reader.messages(connections=connections)):
        if wanted is None or k in wanted:
            yield k, stamp, reader.deserialize(raw, conn.msgtype)


# --- conversion to ROS 2 messages ------------------------------------------------------------
def _header(types: MsgTypes, header: Any) -> Any:
    """A ROS 2 std_msgs/Header from either a ROS 2 or a ROS 1 (with seq) header."""
    return types.Header(stamp=types.Time(sec=int(header.stamp.sec),
                                         nanosec=int(header.stamp.nanosec)),
                        frame_id=str(header.frame_id))


def ros2_cloud(types: MsgTypes, msg: Any) -> Any:
    """A copy of the PointCloud2 ``msg`` (ROS 1 or ROS 2 rosbags object) as ROS 2 type."""
    return types.PointCloud2(
        header=_header(types, msg.header), height=int(msg.height), width=int(msg.width),
        fields=[types.PointField(name=f.name, offset=int(f.offset), datatype=int(f.datatype),
                                 count=int(f.count)) for f in msg.fields],
        is_bigendian=bool(msg.is_bigendian), point_step=int(msg.point_step),
        row_step=int(msg.row_step), data=types.uint8_array(np.asarray(msg.data)),
        is_dense=bool(msg.is_dense))


def segmentation_messages(types: MsgTypes, msg: Any, params: SegmentationParams,
                          up_axis: str = 'z', map_storey: int = 0,
                          room_types: tuple | None = None,
                          outline_tolerance: float = 0.0,
                          previous: Any = None) -> tuple[dict[str, Any], Any]:
    """Segment one cloud, every storey alone; the output messages by topic, and the result.

    With ``previous`` (the BuildingSegmentation of the cloud before, in the same frame) the
    rooms keep the ids of the rooms they overlap there (``core.room_ids.carry_room_ids``).

    The labelled cloud holds every storey; the two maps are those of storey ``map_storey``
    (the nearest segmented one when it is not there), as the node publishes them. With
    ``room_types`` (the Room, RoomArray, OutlineRing and RoomConnection classes)
    ``/rooms/list`` too, every room with its outline (simplified within
    ``outline_tolerance`` [m]) and the connections between them, as the node publishes it.

    Returns
    -------
    messages : dict of topic -> message
    building : BuildingSegmentation

    Raises
    ------
    ValueError
        ``CloudFormatError`` or ``SegmentationError`` with a one-line message.
    """
    points = cloud_to_xyz(msg)
    if len(points) == 0:
        raise CloudFormatError('cloud has no finite point')
    building = carry_room_ids(previous, segment_storeys(to_z_up(points, up_axis), params))
    header = _header(types, msg.header)
    labels = building.labels
    rgb = conversions.point_colours(labels)
    _, pf_map, room_map = conversions.storey_maps(types, header, building, map_storey, up_axis)
    messages = {
        '/rooms/cloud': labelled_cloud(types, header, points, labels, rgb),
        '/rooms/pf_map': pf_map,
        '/rooms/room_map': room_map,
    }
    if room_types is not None:
        room_cls, room_array_cls, ring_cls, connection_cls = room_types
        messages['/rooms/list'] = conversions.room_array(
            room_array_cls, header, building,
            conversions.room_messages(room_cls, types.Point, building, up_axis, ring_cls,
                                      outline_tolerance), connection_cls, types.Point, up_axis)
    return messages, building


# --- bag -------------------------------------------------------------------------------------
def _default_output(in_bag: Path) -> Path:
    name = in_bag.name[:-4] if in_bag.suffix == '.bag' else in_bag.name
    return in_bag.parent / f'{name}_rooms'


def _input_storage(in_bag: Path) -> str:
    if in_bag.is_dir() and any(in_bag.glob('*.mcap')):
        return 'mcap'
    return 'sqlite3'


def _load_params(path: str | None) -> SegmentationParams:
    if path is None:
        return SegmentationParams()
    return SegmentationParams.from_yaml(path)


def run_bag(args: argparse.Namespace) -> int:
    """``room-segmentation bag``: 0 on success, 1 with one error line on stderr."""
    try:
        written = _run_bag(args)
    except (BagError, ValueError, OSError) as exc:
        print(f'room-segmentation: error: {exc}', file=sys.stderr)
        return 1
    print(f'wrote {written}', file=sys.stderr)
    return 0


def _run_bag(args: argparse.Namespace) -> Path:
    in_bag = Path(args.in_bag)
    if args.every is not None and args.every < 1:
        raise BagError(f'--every must be >= 1, got {args.every}')
    if args.map_storey < 0:
        raise BagError(f'--map-storey must be >= 0, got {args.map_storey}')
    if not OUTLINE_TOLERANCE.contains(args.outline_tolerance):
        raise BagError(f'--outline-tolerance must be {OUTLINE_TOLERANCE.describe()}, got'
                       f' {args.outline_tolerance:g}')
    out = Path(args.output) if args.output else _default_output(in_bag)
    if out.exists():
        raise BagError(f'{out} exists already; remove it or pass another --output')
    if not out.parent.is_dir():
        raise BagError(f'folder {out.parent} does not exist')
    params = _load_params(args.config)
    storage = args.storage or _input_storage(in_bag)
    store = _typestore()
    reader = _open_reader(in_bag, store)
    try:
        count = sum(c.msgcount for c in _connections(reader, args.topic))
        indices = selected_indices(count, args.every)
        if not indices:
            raise BagError(f'topic {args.topic} has no messages')
        results = list(_segment_clouds(reader, store, args.topic, indices, params, args.up,
                                       args.map_storey, args.outline_tolerance,
                                       not args.fresh_room_ids))
    finally:
        reader.close()
    if not results:
        raise BagError('no cloud could be segmented')
    _write_bag_atomically(out, storage, results, store)
    return out


def _segment_clouds(reader: Any, store: Any, topic: str, indices: list[int],
                    params: SegmentationParams, up_axis: str, map_storey: int,
                    outline_tolerance: float,
                    stable_ids: bool = True) -> Iterator[tuple[int, dict[str, Any]]]:
    types = rosbags_types(store)
    room_types = (tuple(store.types[f'room_segmentation_interfaces/msg/{n}']
                        for n in INTERFACE_MESSAGES)
                  if ROOM_ARRAY in store.types else None)
    if room_types is None:
        print('room-segmentation: note: the bag gets no /rooms/list: the message definitions'
              ' of room_segmentation_interfaces were not found (build it:'
              ' scripts/build_interfaces.sh, or source its colcon workspace)', file=sys.stderr)
    last: tuple[str, Any] | None = None      # (frame, result) of the last cloud segmented
    for k, stamp, msg in iter_clouds(reader, topic, indices):
        started = time.monotonic()
        previous = (last[1] if stable_ids and last is not None
                    and last[0] == msg.header.frame_id else None)
        try:
            messages, seg = segmentation_messages(types, msg, params, up_axis, map_storey,
                                                  room_types, outline_tolerance, previous)
        except ValueError as exc:
            if len(indices) == 1:
                raise
            print(f'cloud {k} (t={stamp * 1e-9:.3f} s) skipped: {exc}', file=sys.stderr)
            continue
        storeys = f' on {len(seg.storeys)} storeys' if len(seg.storeys) > 1 else ''
        print(f'cloud {k} (t={stamp * 1e-9:.3f} s): {msg.width * msg.height} points,'
              f' {seg.n_rooms} rooms{storeys}, {time.monotonic() - started:.1f} s',
              file=sys.stderr)
        for line in seg.warnings:
            print(f'room-segmentation: warning: cloud {k}: {line}', file=sys.stderr)
        last = (msg.header.frame_id, seg)
        yield stamp, messages


def _write_bag_atomically(out: Path, storage: str, results: list, typestore: Any) -> None:
    from rosbags.rosbag2 import StoragePlugin, Writer

    plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
    staging = Path(tempfile.mkdtemp(prefix=f'.{out.name}.', dir=out.parent))
    try:
        with Writer(staging / out.name, version=Writer.VERSION_LATEST,
                    storage_plugin=plugin) as writer:
            written = {topic for _, messages in results for topic in messages}
            conns = {topic: writer.add_connection(topic, msgtype, typestore=typestore)
                     for topic, msgtype in OUTPUT_TOPICS.items() if topic in written}
            for stamp, messages in results:
                for topic, msg in messages.items():
                    raw = typestore.serialize_cdr(msg, OUTPUT_TOPICS[topic])
                    writer.write(conns[topic], stamp, raw)
        os.replace(staging / out.name, out)
    finally:
        shutil.rmtree(staging, ignore_errors=True)


# --- replay ----------------------------------------------------------------------------------
def run_replay(args: argparse.Namespace) -> int:
    """``room-segmentation replay``: 0 on success, 1 with one error line on stderr."""
    if args.rate < 0:
        print(f'room-segmentation: error: --rate must be >= 0, got {args.rate}',
              file=sys.stderr)
        return 1
    try:
        count = _replay(args)
    except (BagError, ValueError) as exc:
        print(f'room-segmentation: error: {exc}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    print(f'published {count} clouds', file=sys.stderr)
    return 0


def _replay(args: argparse.Namespace) -> int:
    try:
        import rclpy
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    except ImportError as exc:
        raise BagError(f'replay needs rclpy (the ROS 2 Python packages): {exc}') from None
    from sensor_msgs.msg import PointCloud2

    typestore = _typestore()
    types = rosbags_types(typestore)
    reader = _open_reader(Path(args.in_bag), typestore)
    context = rclpy.Context()
    rclpy.init(args=[], context=context)
    try:
        node = rclpy.create_node('room_segmentation_replay', context=context)
        qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
        publisher = node.create_publisher(PointCloud2, args.publish_topic or args.topic, qos)
        deadline = time.monotonic() + max(0.0, args.wait_subscriber)
        while publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
            time.sleep(0.05)
        count, first, started = 0, None, time.monotonic()
        for _, stamp, msg in iter_clouds(reader, args.topic):
            first = stamp if first is None else first
            if args.rate > 0:
                delay = (stamp - first) * 1e-9 / args.rate - (time.monotonic() - started)
                if delay > 0:
                    time.sleep(delay)
            publisher.publish(bytes(typestore.serialize_cdr(ros2_cloud(types, msg),
                                                            POINTCLOUD2)))
            count += 1
        if count == 0:
            raise BagError(f'topic {args.topic} has no messages')
        time.sleep(max(0.0, args.hold))
        node.destroy_node()
        return count
    finally:
        reader.close()
        rclpy.try_shutdown(context=context)


def main(argv: list[str] | None = None) -> int:
    """``python -m room_segmentation.ros.bag_tools {bag,replay} ...`` (same as the CLI's)."""
    parser = argparse.ArgumentParser(prog='room-segmentation')
    sub = parser.add_subparsers(dest='command', required=True)
    configure_bag_parser(sub.add_parser('bag', help='segment clouds of a bag into a new bag'))
    configure_replay_parser(sub.add_parser('replay', help='publish the clouds of a bag'))
    args = parser.parse_args(argv)
    return run_bag(args) if args.command == 'bag' else run_replay(args)


if __name__ == '__main__':
    raise SystemExit(main())
