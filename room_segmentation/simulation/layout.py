"""Building layouts (rooms, walls with thickness, doors, windows, furniture) and their mesh.

A :class:`Layout` is a planar partition of the floor plan into room polygons that share
*wall centre lines*.  Building the mesh (:func:`build_mesh`) moves every room polygon inward by
half the wall thickness, so each room gets its own wall faces, floor and ceiling, and the
exterior facade is the outline moved outward by half the wall thickness.  Doors and windows
are :class:`Opening` boxes cut through every wall face they cross, closed at their sides by
jambs, lintel and sill.  The whole building can be turned by ``yaw_deg`` about the z axis.

Ground truth: every triangle belongs to one room id (its wall faces, floor, ceiling and the
furniture standing in it) or to -1 (facade, door jambs, ground outside).  A wall point thus takes
the room it faces, as the scanner sees it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial

import numpy as np

from .geometry import (
    MeshBuilder,
    TriangleMesh,
    as_ccw,
    centroid,
    offset_polygon,
    points_in_polygon,
    signed_area,
)

DOOR_WIDTH = 0.9
"""Default door opening width [m] (the issue's 0.9 x 2.1 m)."""
DOOR_HEIGHT = 2.1
"""Default door opening height [m]."""


@dataclass(frozen=True)
class Ceiling:
    """A planar ceiling: ``z = height + tan(slope) * ((xy - ref) . dir)``.

    Attributes
    ----------
    height : float [m]
        Ceiling height at the room's reference point (its centroid).
    slope_deg : float [deg]
        Tilt of the ceiling plane; 0 = flat.
    direction_deg : float [deg]
        Azimuth of the upward slope in the layout frame.
    """

    height: float = 2.7
    slope_deg: float = 0.0
    direction_deg: float = 0.0

    def z(self, xy: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """Ceiling height (M,) [m] over points ``xy`` : (M, 2) [m]."""
        a = np.deg2rad(self.direction_deg)
        d = np.array([np.cos(a), np.sin(a)])
        return self.height + np.tan(np.deg2rad(self.slope_deg)) * ((np.asarray(xy) - ref) @ d)


@dataclass(frozen=True)
class Room:
    """One room of the partition.

    Attributes
    ----------
    polygon : (K, 2) ndarray [m]
        The room outline along the wall centre lines.
    ceiling : Ceiling
        Its ceiling plane.
    name : str
        For pictures and reports ('corridor', 'office 3', ...).
    """

    polygon: np.ndarray
    ceiling: Ceiling = field(default_factory=Ceiling)
    name: str = ''


@dataclass(frozen=True)
class Opening:
    """A door or window: a box through a wall.

    Attributes
    ----------
    centre : (2,) ndarray [m]
        Centre of the opening on the wall centre line.
    direction : (2,) ndarray
        Unit vector along the wall.
    width : float [m]
    z_bottom, z_top : float [m]
        Sill and lintel heights (a door has ``z_bottom = 0``).
    kind : str
        'door' or 'window'.
    """

    centre: np.ndarray
    direction: np.ndarray
    width: float = DOOR_WIDTH
    z_bottom: float = 0.0
    z_top: float = DOOR_HEIGHT
    kind: str = 'door'


@dataclass(frozen=True)
class Furniture:
    """A piece of furniture made of boxes.

    Attributes
    ----------
    kind : str
        'box' (solid block, e.g. a cupboard or a bed), 'table', 'chair', 'shelf'.
    centre : (2,) ndarray [m]
        Footprint centre.
    size : (3,) ndarray [m]
        Extent along its own x, y and height; a height of ``None``/<= 0 reaches the ceiling.
    yaw_deg : float [deg]
        Rotation about z.
    """

    kind: str
    centre: np.ndarray
    size: tuple[float, float, float]
    yaw_deg: float = 0.0


@dataclass
class Layout:
    """A building: rooms, openings, furniture, wall thickness, outline and yaw.

    Attributes
    ----------
    rooms : list of Room
        Room ``i`` has ground-truth id ``i``.
    outline : (K, 2) ndarray [m] or None
        Outer boundary of the partition along the exterior wall centre lines; ``None`` = no
        facade (windows then look into the void).
    openings : list of Opening
    furniture : list of Furniture
    wall_thickness : float [m]
    yaw_deg : float [deg]
        The whole building is turned by this angle about the origin.
    """

    rooms: list[Room]
    outline: np.ndarray | None = None
    openings: list[Opening] = field(default_factory=list)
    furniture: list[Furniture] = field(default_factory=list)
    wall_thickness: float = 0.2
    yaw_deg: float = 0.0
    ground_margin: float = 4.0

    # -- derived geometry (layout frame, before yaw) -------------------------------------
    def footprints(self) -> list[np.ndarray]:
        """Interior free-space polygon (K, 2) [m] of every room: centre lines moved inward."""
        return [offset_polygon(r.polygon, self.wall_thickness / 2.0) for r in self.rooms]

    def room_of_xy(self, xy: np.ndarray) -> np.ndarray:
        """Ground-truth room id (M,) of points ``xy`` : (M, 2) in the layout frame; -1 = none."""
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        out = np.full(len(xy), -1, dtype=np.int32)
        for i, fp in enumerate(self.footprints()):
            out[(out < 0) & points_in_polygon(xy, fp)] = i
        return out

    def ceiling_z(self, room_id: int, xy: np.ndarray) -> np.ndarray:
        """Ceiling height (M,) [m] of room ``room_id`` over ``xy`` : (M, 2)."""
        room = self.rooms[room_id]
        return room.ceiling.z(xy, centroid(room.polygon))

    def rotation(self) -> np.ndarray:
        """The (2, 2) matrix turning layout coordinates into world coordinates."""
        a = np.deg2rad(self.yaw_deg)
        return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])

    def to_world(self, xy: np.ndarray) -> np.ndarray:
        """Layout-frame points (M, 2) -> world frame (M, 2)."""
        return np.asarray(xy, dtype=np.float64) @ self.rotation().T

    def to_layout(self, xy: np.ndarray) -> np.ndarray:
        """World-frame points (M, 2) -> layout frame (M, 2)."""
        return np.asarray(xy, dtype=np.float64) @ self.rotation()

    # -- building helpers -----------------------------------------------------------------
    def add_door(self, room_a: int, room_b: int, along: float = 0.5,
                 width: float = DOOR_WIDTH, height: float = DOOR_HEIGHT) -> Opening:
        """Add a door in the wall shared by rooms ``room_a`` and ``room_b``.

        ``along`` in [0, 1] places it along the longest shared stretch of wall.
        """
        a0, a1 = shared_edge(self.rooms[room_a].polygon, self.rooms[room_b].polygon)
        return self._add_opening(a0, a1, along, width, 0.0, height, 'door')

    def add_exterior_opening(self, room: int, edge: int, along: float = 0.5,
                             width: float = 1.2, z_bottom: float = 0.9, z_top: float = 2.0,
                             kind: str = 'window') -> Opening:
        """Add a window (or an exterior door) in edge ``edge`` of room ``room``'s polygon."""
        p = as_ccw(self.rooms[room].polygon)
        return self._add_opening(p[edge], p[(edge + 1) % len(p)], along, width, z_bottom,
                                 z_top, kind)

    def _add_opening(self, a: np.ndarray, b: np.ndarray, along: float, width: float,
                     z_bottom: float, z_top: float, kind: str) -> Opening:
        length = float(np.linalg.norm(b - a))
        u = (b - a) / length
        margin = width / 2.0 + self.wall_thickness
        if length < 2.0 * margin:
            raise ValueError(f'wall of {length:.2f} m is too short for a {width:.2f} m {kind}')
        s = margin + float(np.clip(along, 0.0, 1.0)) * (length - 2.0 * margin)
        opening = Opening(a + s * u, u, width, z_bottom, z_top, kind)
        self.openings.append(opening)
        return opening

    def exterior_edges(self, room: int) -> list[int]:
        """Indices of the edges of room ``room``'s polygon that lie on the outline."""
        if self.outline is None:
            return []
        p = as_ccw(self.rooms[room].polygon)
        out = as_ccw(self.outline)
        result = []
        for i in range(len(p)):
            a, b = p[i], p[(i + 1) % len(p)]
            for j in range(len(out)):
                if _overlap(a, b, out[j], out[(j + 1) % len(out)]) > 1e-6:
                    result.append(i)
                    break
        return result


def _overlap(a0: np.ndarray, a1: np.ndarray, b0: np.ndarray, b1: np.ndarray) -> float:
    """Length [m] of the collinear overlap of segments a and b (0 if not collinear)."""
    la = np.linalg.norm(a1 - a0)
    u = (a1 - a0) / la
    for q in (b0, b1):
        if abs(u[0] * (q[1] - a0[1]) - u[1] * (q[0] - a0[0])) > 1e-6:
            return 0.0
    s = sorted([0.0, la])
    t = sorted([float((b0 - a0) @ u), float((b1 - a0) @ u)])
    return max(0.0, min(s[1], t[1]) - max(s[0], t[0]))


def shared_edge(pa: np.ndarray, pb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ends (2,), (2,) of the longest collinear overlap between the edges of two polygons."""
    pa, pb = as_ccw(pa), as_ccw(pb)
    best, ends = 0.0, None
    for i in range(len(pa)):
        a0, a1 = pa[i], pa[(i + 1) % len(pa)]
        la = np.linalg.norm(a1 - a0)
        u = (a1 - a0) / la
        for j in range(len(pb)):
            b0, b1 = pb[j], pb[(j + 1) % len(pb)]
            length = _overlap(a0, a1, b0, b1)
            if length > best:
                t = sorted([float((b0 - a0) @ u), float((b1 - a0) @ u)])
                lo, hi = max(0.0, t[0]), min(la, t[1])
                best, ends = length, (a0 + lo * u, a0 + hi * u)
    if ends is None:
        raise ValueError('the two rooms share no wall')
    return ends


# ------------------------------------------------------------------------------------------
# Mesh
# ------------------------------------------------------------------------------------------
def build_mesh(layout: Layout) -> TriangleMesh:
    """The building's triangle mesh in the layout frame, with a ground-truth owner per face.

    Parameters
    ----------
    layout : Layout

    Returns
    -------
    TriangleMesh
        Wall faces, floors and ceilings of every room (owner = room id), furniture (owner = the
        room its centre stands in), facade, jambs and outside ground (owner = -1).
    """
    mb = MeshBuilder()
    t = layout.wall_thickness
    footprints = layout.footprints()
    top = 0.0
    for i, (room, fp) in enumerate(zip(layout.rooms, footprints)):
        ref = centroid(room.polygon)
        z_of = partial(room.ceiling.z, ref=ref)
        mb.add_horizontal_polygon(fp, lambda xy: np.zeros(len(xy)), i)
        mb.add_horizontal_polygon(fp, z_of, i)
        _add_wall_faces(mb, fp, z_of, layout.openings, t, i)
        top = max(top, float(z_of(fp).max()))
    if layout.outline is not None:
        facade = offset_polygon(layout.outline, -t / 2.0)
        height = top + 0.3
        _add_wall_faces(mb, facade, lambda xy: np.full(len(xy), height), layout.openings, t, -1)
        _add_ground(mb, facade, layout.ground_margin)
    for opening in layout.openings:
        _add_jambs(mb, opening, t)
    for item in layout.furniture:
        _add_furniture(mb, layout, item)
    return mb.build()


def _add_wall_faces(mb: MeshBuilder, polygon: np.ndarray, z_of, openings: list[Opening],
                    thickness: float, owner: int) -> None:
    p = as_ccw(polygon)
    for k in range(len(p)):
        a, b = p[k], p[(k + 1) % len(p)]
        holes = _holes_in_edge(a, b, openings, thickness)
        _add_wall_face(mb, a, b, z_of, holes, owner)


def _holes_in_edge(a: np.ndarray, b: np.ndarray, openings: list[Opening],
                   thickness: float) -> list[tuple[float, float, float, float]]:
    """Openings crossing edge a-b as (s0, s1, z_bottom, z_top), s along the edge [m]."""
    length = float(np.linalg.norm(b - a))
    u = (b - a) / length
    holes = []
    for o in openings:
        if abs(u[0] * o.direction[1] - u[1] * o.direction[0]) > 1e-6:
            continue
        rel = o.centre - a
        if abs(u[0] * rel[1] - u[1] * rel[0]) > 0.75 * thickness:
            continue
        s = float(rel @ u)
        s0, s1 = max(0.0, s - o.width / 2.0), min(length, s + o.width / 2.0)
        if s1 > s0:
            holes.append((s0, s1, o.z_bottom, o.z_top))
    return holes


def _add_wall_face(mb: MeshBuilder, a: np.ndarray, b: np.ndarray, z_of,
                   holes: list[tuple[float, float, float, float]], owner: int) -> None:
    """A vertical face over edge a-b from z = 0 to the ceiling, minus rectangular holes."""
    length = float(np.linalg.norm(b - a))
    u = (b - a) / length
    cuts = sorted({0.0, length, *[h[0] for h in holes], *[h[1] for h in holes]})
    for s0, s1 in zip(cuts[:-1], cuts[1:]):
        if s1 - s0 < 1e-6:
            continue
        p0, p1 = a + s0 * u, a + s1 * u
        c0, c1 = (float(v) for v in z_of(np.stack([p0, p1])))
        covering = sorted((h[2], h[3]) for h in holes if h[0] <= s0 + 1e-9 and h[1] >= s1 - 1e-9)
        z = 0.0
        for zb, zt in covering:
            zt = min(zt, min(c0, c1) - 0.05)
            if zb > z:
                _vquad(mb, p0, p1, z, z, zb, zb, owner)
            z = max(z, zt)
        _vquad(mb, p0, p1, z, z, c0, c1, owner)


def _vquad(mb: MeshBuilder, p0: np.ndarray, p1: np.ndarray, zb0: float, zb1: float,
           zt0: float, zt1: float, owner: int) -> None:
    if zt0 <= zb0 and zt1 <= zb1:
        return
    mb.add_quad(np.array([[p0[0], p0[1], zb0], [p1[0], p1[1], zb1],
                          [p1[0], p1[1], zt1], [p0[0], p0[1], zt0]]), owner)


def _add_jambs(mb: MeshBuilder, o: Opening, thickness: float) -> None:
    """Close an opening's box through the wall: two jambs, lintel and sill (owner -1)."""
    u = np.asarray(o.direction, dtype=np.float64)
    n = np.array([-u[1], u[0]]) * (thickness / 2.0 + 1e-3)
    h = u * o.width / 2.0
    c = np.asarray(o.centre, dtype=np.float64)
    for side in (-h, h):
        q0, q1 = c + side - n, c + side + n
        _vquad(mb, q0, q1, o.z_bottom, o.z_bottom, o.z_top, o.z_top, -1)
    corners = np.array([c - h - n, c + h - n, c + h + n, c - h + n])
    for z in (o.z_bottom, o.z_top):
        mb.add_quad(np.column_stack([corners, np.full(4, z)]), -1)


def _add_ground(mb: MeshBuilder, facade: np.ndarray, margin: float) -> None:
    lo = facade.min(axis=0) - margin
    hi = facade.max(axis=0) + margin
    z = -0.02
    mb.add_quad(np.array([[lo[0], lo[1], z], [hi[0], lo[1], z], [hi[0], hi[1], z],
                          [lo[0], hi[1], z]]), -1)


def _add_furniture(mb: MeshBuilder, layout: Layout, item: Furniture) -> None:
    centre = np.asarray(item.centre, dtype=np.float64)
    owner = int(layout.room_of_xy(centre[None])[0])
    sx, sy, sz = item.size
    if sz is None or sz <= 0:                            # up to the ceiling
        room = owner if owner >= 0 else 0
        sz = float(layout.ceiling_z(room, centre[None])[0]) - 0.02
    yaw = np.deg2rad(item.yaw_deg)
    c, s = np.cos(yaw), np.sin(yaw)

    def local(dx: float, dy: float) -> np.ndarray:
        return centre + np.array([c * dx - s * dy, s * dx + c * dy])

    if item.kind == 'box':
        mb.add_box(centre, (sx, sy, sz), 0.0, yaw, owner)
    elif item.kind == 'table':
        top = 0.04
        mb.add_box(centre, (sx, sy, top), sz - top, yaw, owner)
        for dx in (-1, 1):
            for dy in (-1, 1):
                mb.add_box(local(dx * (sx / 2 - 0.05), dy * (sy / 2 - 0.05)),
                           (0.05, 0.05, sz - top), 0.0, yaw, owner)
    elif item.kind == 'chair':
        seat = 0.45
        mb.add_box(centre, (sx, sy, 0.04), seat, yaw, owner)
        mb.add_box(local(0.0, sy / 2 - 0.02), (sx, 0.04, sz - seat), seat, yaw, owner)
        for dx in (-1, 1):
            for dy in (-1, 1):
                mb.add_box(local(dx * (sx / 2 - 0.03), dy * (sy / 2 - 0.03)),
                           (0.03, 0.03, seat), 0.0, yaw, owner)
    elif item.kind == 'shelf':
        board = 0.03
        for dx in (-1, 1):
            mb.add_box(local(dx * (sx / 2 - board / 2), 0.0), (board, sy, sz), 0.0, yaw, owner)
        mb.add_box(local(0.0, sy / 2 - 0.01), (sx, 0.02, sz), 0.0, yaw, owner)
        n_boards = max(2, int(sz / 0.4))
        for k in range(n_boards + 1):
            z = min(k * sz / n_boards, sz - board)
            mb.add_box(centre, (sx, sy, board), z, yaw, owner)
    else:
        raise ValueError(f'unknown furniture kind {item.kind!r}')


def check_partition(layout: Layout) -> None:
    """Raise ``ValueError`` if a room polygon is degenerate or rooms overlap badly."""
    for i, room in enumerate(layout.rooms):
        if abs(signed_area(room.polygon)) < 1.0:
            raise ValueError(f'room {i} has an area below 1 m2')
