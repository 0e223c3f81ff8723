"""A :class:`~room_segmentation.core.Segmentation` -> ROS messages (maps, room list, markers).

Nothing here segments: every value comes from the ``Segmentation`` object of
:func:`room_segmentation.core.segment_rooms`. The 2D maps follow nav_msgs/OccupancyGrid: cell
``(i, j)`` of ``Segmentation.pf_map``/``room_map`` is ``data[j * width + i]`` with
``width = nx``, ``height = ny`` and ``resolution = voxel_size``; ``info.origin`` is the corner of
cell (0, 0) at the bottom of the voxel grid, in the frame of the input cloud.

Encodings
---------
``rooms/pf_map``
    ``round(100 * PF / max PF)`` in 0..100 (the 2D PF map of §3.2 scaled to the largest value
    of this map); -1 where the PF map is NaN (no interior free voxel in the stack).
``rooms/room_map``
    The room id for ids 0..126; :data:`ROOM_ID_OVERFLOW` (127) for any room id above 126 (the
    int8 cells cannot hold more; use the ``rooms/cloud`` room_id field, the room list or the
    ``rooms/get_room_id`` service for exact ids); -1 in no room.

Up axis
-------
The core works with z up. For clouds recorded with y up (``up_axis: y``) points are rotated by
``to_z_up`` before segmentation, results are rotated back by ``from_z_up``, and the
maps' ``info.origin.orientation`` carries the rotation, so every output is in the input frame
(the rotation of :mod:`room_segmentation.io.axes`, shared with the CLI).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from room_segmentation.core import BuildingSegmentation, Segmentation
from room_segmentation.io.axes import from_z_up

ROOM_ID_OVERFLOW = 127
"""room_map cell value for room ids that do not fit into an int8 cell (> 126)."""


def map_orientation(up_axis: str) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) of the 2D maps' plane in the input frame."""
    if up_axis == 'z':
        return 0.0, 0.0, 0.0, 1.0
    half = math.sqrt(0.5)
    return -half, 0.0, 0.0, half  # rotation by -90 deg about x, the inverse of to_z_up


def scaled_pf_map(pf_map: np.ndarray) -> np.ndarray:
    """The 2D PF map ``pf_map`` : (nx, ny) float32 [m] as int8 occupancy values.

    Returns
    -------
    (nx, ny) int8 ndarray
        ``round(100 * PF / max PF)`` in 0..100, -1 where ``pf_map`` is NaN.
    """
    pf_map = np.asarray(pf_map, dtype=np.float64)
    known = np.isfinite(pf_map)
    out = np.full(pf_map.shape, -1, dtype=np.int8)
    peak = float(pf_map[known].max()) if known.any() else 0.0
    if peak > 0.0:
        out[known] = np.clip(np.rint(100.0 * pf_map[known] / peak), 0, 100).astype(np.int8)
    else:
        out[known] = 0
    return out


def encoded_room_map(room_map: np.ndarray) -> np.ndarray:
    """``room_map`` : (nx, ny) int32 -> (nx, ny) int8 cells (see the module's encodings)."""
    room_map = np.asarray(room_map)
    out = np.where(room_map < 0, -1, np.minimum(room_map, ROOM_ID_OVERFLOW))
    return out.astype(np.int8)


def occupancy_grid(types: Any, header: Any, cells: np.ndarray, seg: Segmentation,
                   up_axis: str = 'z') -> Any:
    """Wrap (nx, ny) int8 ``cells`` on the grid of ``seg`` into a nav_msgs/OccupancyGrid."""
    grid = seg.grid
    nx, ny = cells.shape
    corner = from_z_up(np.asarray(grid.origin, dtype=np.float64)[None, :], up_axis)[0]
    qx, qy, qz, qw = map_orientation(up_axis)
    pose = types.Pose(position=types.Point(x=float(corner[0]), y=float(corner[1]),
                                           z=float(corner[2])),
                      orientation=types.Quaternion(x=qx, y=qy, z=qz, w=qw))
    info = types.MapMetaData(map_load_time=header.stamp, resolution=float(grid.voxel_size),
                             width=int(nx), height=int(ny), origin=pose)
    return types.OccupancyGrid(header=header, info=info,
                               data=types.int8_array(np.ascontiguousarray(cells.T).ravel()))


def pf_map_grid(types: Any, header: Any, seg: Segmentation, up_axis: str = 'z') -> Any:
    """``rooms/pf_map``: the 2D PF map of §3.2 scaled to 0..100 (-1 outside)."""
    return occupancy_grid(types, header, scaled_pf_map(seg.pf_map), seg, up_axis)


def room_map_grid(types: Any, header: Any, seg: Segmentation, up_axis: str = 'z') -> Any:
    """``rooms/room_map``: room id per cell (ids above 126 saturate at 127, -1 = none)."""
    return occupancy_grid(types, header, encoded_room_map(seg.room_map), seg, up_axis)


def storey_maps(types: Any, header: Any, building: BuildingSegmentation, map_storey: int,
                up_axis: str = 'z') -> tuple[int, Any, Any]:
    """``(storey shown, rooms/pf_map, rooms/room_map)`` of storey ``map_storey``.

    The 2D maps hold one storey: ``map_storey``, or the nearest one that was segmented
    (:meth:`BuildingSegmentation.nearest_result`).
    """
    k, seg = building.nearest_result(map_storey)
    return k, pf_map_grid(types, header, seg, up_axis), room_map_grid(types, header, seg, up_axis)


def point_colours(room_ids: np.ndarray) -> np.ndarray:
    """The shared room palette for ``room_ids`` : (N,) int -> (N, 3) uint8 (grey for -1)."""
    from room_segmentation.render.palette import room_colours

    ids, inverse = np.unique(np.asarray(room_ids, dtype=np.int64), return_inverse=True)
    return np.asarray(room_colours(ids), dtype=np.uint8)[inverse.reshape(-1)]


def storey_results(result: Segmentation | BuildingSegmentation) -> list[tuple[int, Segmentation]]:
    """``(storey, Segmentation)`` of each segmented storey; a ``Segmentation`` is storey 0."""
    if isinstance(result, BuildingSegmentation):
        return result.results
    return [(0, result)]


def room_messages(room_cls: Any, point_cls: Any, result: Segmentation | BuildingSegmentation,
                  up_axis: str = 'z', ring_cls: Any = None, tolerance: float = 0.0) -> list:
    """room_segmentation_interfaces/Room for every room of every storey, in the input frame.

    With ``ring_cls`` (room_segmentation_interfaces/OutlineRing) each Room gets its
    ``outline`` (:func:`outline_rings`, simplified within ``tolerance`` [m]).
    """
    return [message for k, seg in storey_results(result)
            for message in _storey_room_messages(room_cls, point_cls, seg, k, up_axis,
                                                 ring_cls, tolerance)]


def room_array(array_cls: Any, header: Any, result: Segmentation | BuildingSegmentation,
               rooms: list, connection_cls: Any, point_cls: Any, up_axis: str = 'z') -> Any:
    """``rooms/list``: the RoomArray of ``rooms`` and of ``result``'s connections.

    ``rooms`` are the :func:`room_messages` (the node keeps them for rooms/get_room_id); the
    connections are the :func:`connection_messages` of ``result``.
    """
    return array_cls(header=header,
                     resolution=float(storey_results(result)[0][1].grid.voxel_size),
                     rooms=rooms, connections=connection_messages(connection_cls, point_cls,
                                                                  result, up_axis))


def connection_messages(connection_cls: Any, point_cls: Any,
                        result: Segmentation | BuildingSegmentation,
                        up_axis: str = 'z') -> list:
    """room_segmentation_interfaces/RoomConnection for every connection of every storey.

    ``Segmentation.connections``: where two rooms touch on the room map, with the centre in
    the input frame at the two rooms' mean lowest point.
    """
    out = []
    for _, seg in storey_results(result):
        for c in seg.connections:
            centre = from_z_up(seg.connection_centre(c)[None], up_axis)[0]
            out.append(connection_cls(
                room_a=int(c.rooms[0]), room_b=int(c.rooms[1]), width_m=float(c.width_m),
                centre=point_cls(x=float(centre[0]), y=float(centre[1]), z=float(centre[2]))))
    return out


def outline_rings(seg: Segmentation, room: Any, up_axis: str = 'z',
                  tolerance: float = 0.0) -> list[tuple[np.ndarray, bool]]:
    """The rings of a room's outline on its storey's room map, in the input frame.

    Parameters
    ----------
    seg : Segmentation
        The room's storey.
    room : Room
    up_axis : {'z', 'y'}
    tolerance : float [m]
        0: the room map's cell edges; above 0: simplified, the rings of neighbouring rooms
        sharing their edges (``Segmentation.room_outlines``).

    Returns
    -------
    list of ((K, 3) float64 ndarray [m], bool)
        Each ring's corners at the room's floor height (``Room.floor_height``, z-up) and
        whether it bounds a hole: each piece's outer ring (counter-clockwise seen from above),
        then its holes (clockwise), the largest piece first (``Segmentation.room_outlines``).
    """
    out = []
    for rings in seg.room_outlines(tolerance).get(int(room.room_id), []):
        for k, ring in enumerate(rings):
            xyz = np.empty((len(ring), 3))
            xyz[:, :2] = ring
            xyz[:, 2] = room.floor_height
            out.append((from_z_up(xyz, up_axis), k > 0))
    return out


def _storey_room_messages(room_cls: Any, point_cls: Any, seg: Segmentation, storey: int,
                          up_axis: str, ring_cls: Any = None, tolerance: float = 0.0) -> list:
    out = []
    for room in seg.rooms:
        outline = [] if ring_cls is None else [
            ring_cls(points=[point_cls(x=float(p[0]), y=float(p[1]), z=float(p[2]))
                             for p in xyz], hole=hole)
            for xyz, hole in outline_rings(seg, room, up_axis, tolerance)]
        centroid = from_z_up(np.asarray(room.centroid, dtype=np.float64)[None], up_axis)[0]
        corners = from_z_up(np.stack([room.bbox_min, room.bbox_max]).astype(np.float64),
                            up_axis)
        lo, hi = corners.min(axis=0), corners.max(axis=0)
        out.append(room_cls(
            room_id=int(room.room_id), storey=int(storey), area_m2=float(room.area_m2),
            centroid=point_cls(x=float(centroid[0]), y=float(centroid[1]),
                               z=float(centroid[2])),
            point_count=int(room.point_count),
            bbox_min=point_cls(x=float(lo[0]), y=float(lo[1]), z=float(lo[2])),
            bbox_max=point_cls(x=float(hi[0]), y=float(hi[1]), z=float(hi[2])),
            height_m=float(room.height_m), volume_m3=float(room.volume_m3),
            floor_z=float(room.floor_z),
            **({} if ring_cls is None else {'outline': outline})))
    return out


def room_markers(header: Any, result: Segmentation | BuildingSegmentation,
                 up_axis: str = 'z', tolerance: float = 0.0) -> Any:
    """``rooms/markers``: room ids at the centroids, the rooms' outlines, the room graph.

    The outline is a LINE_LIST of the edges of the room's outline rings (:func:`outline_rings`,
    on its storey's room map), drawn at the floor of the room (``Room.floor_height``), for the
    rooms of every storey; per storey, the room graph (ns ``room_graph``:
    lines from the rooms' centroids to each of their connections, :func:`_graph_marker`). A
    DELETEALL marker first clears older rooms in RViz.

    Returns
    -------
    visualization_msgs/MarkerArray
    """
    from visualization_msgs.msg import Marker, MarkerArray

    markers = [Marker(header=header, ns='rooms', id=0, action=Marker.DELETEALL)]
    for k, seg in storey_results(result):
        markers += _storey_markers(header, seg, up_axis, tolerance)
        markers.append(_graph_marker(header, seg, k, up_axis))
    return MarkerArray(markers=markers)


def _graph_marker(header: Any, seg: Segmentation, storey: int, up_axis: str) -> Any:
    """The room graph of one storey as a LINE_LIST (ns ``room_graph``, id = the storey).

    For each connection (``Segmentation.connections``), a line from each of its two rooms'
    centroids to its centre, all at the connection's height (the rooms' floor).
    """
    from geometry_msgs.msg import Point
    from std_msgs.msg import ColorRGBA
    from visualization_msgs.msg import Marker

    xyz = []
    for c in seg.connections:
        centre = seg.connection_centre(c)
        for room_id in c.rooms:
            room = seg.room_by_id(room_id)
            if room is None or not np.isfinite(room.centroid).all():
                continue
            xyz += [[room.centroid[0], room.centroid[1], centre[2]], centre]
    xyz = from_z_up(np.asarray(xyz, dtype=np.float64).reshape(-1, 3), up_axis)
    marker = Marker(header=header, ns='room_graph', id=int(storey), type=Marker.LINE_LIST,
                    action=Marker.ADD, points=[Point(x=float(p[0]), y=float(p[1]),
                                                     z=float(p[2])) for p in xyz])
    marker.pose.orientation.w = 1.0
    marker.scale.x = 0.5 * float(seg.grid.voxel_size)
    marker.color = ColorRGBA(r=1.0, g=1.0, b=0.0, a=1.0)
    return marker


def _storey_markers(header: Any, seg: Segmentation, up_axis: str,
                    tolerance: float = 0.0) -> list:
    """The text and outline markers of the rooms of one storey's result."""
    from geometry_msgs.msg import Point
    from std_msgs.msg import ColorRGBA
    from visualization_msgs.msg import Marker

    markers = []
    colours = point_colours(np.array([r.room_id for r in seg.rooms], dtype=np.int64))
    s = float(seg.grid.voxel_size)
    for room, rgb in zip(seg.rooms, colours):
        r, g, b = (float(c) / 255.0 for c in rgb)
        centre = from_z_up(np.asarray(room.centroid, dtype=np.float64)[None], up_axis)[0]
        text = Marker(header=header, ns='room_ids', id=int(room.room_id),
                      type=Marker.TEXT_VIEW_FACING, action=Marker.ADD,
                      text=str(int(room.room_id)))
        text.pose.position = Point(x=float(centre[0]), y=float(centre[1]), z=float(centre[2]))
        text.pose.orientation.w = 1.0
        text.scale.z = max(0.5, 3.0 * s)
        text.color = ColorRGBA(r=1.0, g=1.0, b=1.0, a=1.0)
        markers.append(text)

        edges = [np.stack([ring, np.roll(ring, -1, axis=0)], axis=1)
                 for ring, _ in outline_rings(seg, room, up_axis, tolerance)]
        xyz = np.concatenate(edges).reshape(-1, 3) if edges else np.zeros((0, 3))
        outline = Marker(header=header, ns='room_outlines', id=int(room.room_id),
                         type=Marker.LINE_LIST, action=Marker.ADD,
                         points=[Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))
                                 for p in xyz])
        outline.pose.orientation.w = 1.0
        outline.scale.x = 0.25 * s
        outline.color = ColorRGBA(r=r, g=g, b=b, a=1.0)
        markers.append(outline)
    return markers
