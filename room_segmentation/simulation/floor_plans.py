"""Corridor-free floor plans: a footprint cut into rooms by recursive partition walls.

The office buildings of :mod:`.buildings` all have one shape: rooms on both sides of one
straight corridor. A flat, a small practice or a house has none: its rooms open onto one
another, some through two or three doors, a hall among them is just another room, and small
rooms (a bath, a store) sit between large ones. :func:`floor_plan_building` draws such plans
by binary space partition: the footprint is cut in two by a straight partition wall across its
longer extent, and each part again, until the parts are room-sized. With ``slant_deg`` > 0 the
cuts are turned off the perpendicular, so walls meet at other angles than 90 degrees.

Doors join the rooms along a random spanning tree of the rooms that share enough wall (every
room can be reached) and a few more at random, so some rooms have several doors; a share of
them are double doors. The rest (windows, ceilings, furniture) is as in :mod:`.buildings`.

Every generator is deterministic for a given seed.
"""

from __future__ import annotations

import numpy as np

from .buildings import CLUTTER_LEVELS, add_windows, furnish, room_ceiling
from .geometry import as_ccw, signed_area
from .layout import DOOR_WIDTH, Layout, Room, shared_edge

DOUBLE_DOOR_WIDTH = 1.5
"""Width [m] of a double door."""


def floor_plan_building(seed: int = 0, width: tuple[float, float] = (11.0, 16.0),
                        depth: tuple[float, float] = (8.0, 12.0),
                        room_area: tuple[float, float] = (7.0, 28.0), min_side: float = 2.2,
                        slant_deg: float = 0.0, yaw_deg: float = 0.0, sloped: bool = False,
                        clutter: str = 'normal', extra_doors: float = 0.25,
                        double_doors: float = 0.2, wall_thickness: float = 0.2) -> Layout:
    """A rectangular footprint cut into rooms by recursive straight walls, doors between rooms.

    Parameters
    ----------
    seed : int
    width, depth : (min, max) [m]
        Ranges the footprint's sides are drawn from.
    room_area : (min, max) [m2]
        Each part is cut again while its area exceeds a target drawn from this range (so one
        plan holds small and large rooms); parts that cannot be cut stay larger.
    min_side : float [m]
        Least width of a room across and along every cut (a door needs 1.3 m of wall).
    slant_deg : float [deg]
        Cuts are turned by up to this angle off the perpendicular to a part's longer extent;
        0 = every wall at 90 degrees (Manhattan).
    yaw_deg : float [deg]
        Rotation of the whole building.
    sloped : bool
        Tilted ceilings in every room.
    clutter : str
        One of ``CLUTTER_LEVELS``.
    extra_doors : float in [0, 1]
        Probability of a door between two rooms that share a wall but are not joined by the
        spanning tree.
    double_doors : float in [0, 1]
        Probability that a door is 1.5 m wide instead of 0.9 m (a lintel stays above it).
    wall_thickness : float [m]

    Returns
    -------
    Layout
        Rooms numbered in the order the partition leaves them; no corridor.
    """
    if clutter not in CLUTTER_LEVELS:
        raise ValueError(f'clutter must be one of {CLUTTER_LEVELS}, got {clutter!r}')
    if not (0.0 <= slant_deg < 45.0):
        raise ValueError(f'slant_deg must be in [0, 45), got {slant_deg}')
    rng = np.random.default_rng(seed)
    w, d = rng.uniform(*width), rng.uniform(*depth)
    outline = np.array([[0.0, 0.0], [w, 0.0], [w, d], [0.0, d]])
    parts = _partition(outline, rng, room_area, min_side, np.deg2rad(slant_deg))
    rooms = [Room(p, room_ceiling(p, rng, sloped), f'room {k}') for k, p in enumerate(parts)]
    layout = Layout(rooms, outline=outline, wall_thickness=wall_thickness, yaw_deg=yaw_deg)
    # a shared wall that takes the widest door: Layout.add_door keeps half the door and a wall
    # thickness free at either end
    min_wall = 2.0 * (DOUBLE_DOOR_WIDTH / 2 + wall_thickness) + 0.1
    for a, b in _door_pairs(parts, rng, extra_doors, min_wall):
        door = DOUBLE_DOOR_WIDTH if rng.random() < double_doors else DOOR_WIDTH
        layout.add_door(a, b, along=rng.uniform(0.1, 0.9), width=door)
    add_windows(layout, rng, range(len(rooms)))
    furnish(layout, rng, clutter)
    return layout


def _partition(polygon: np.ndarray, rng: np.random.Generator, room_area: tuple[float, float],
               min_side: float, slant: float) -> list[np.ndarray]:
    """Cut ``polygon`` (convex, (K, 2) [m]) recursively; the room polygons, CCW, in order."""
    todo, done = [as_ccw(polygon)], []
    while todo:
        part = todo.pop()
        area = abs(signed_area(part))
        if area <= rng.uniform(*room_area):
            done.append(part)
            continue
        pieces = _cut(part, rng, min_side, slant)
        if pieces is None:
            done.append(part)
        else:
            todo.extend(pieces[::-1])
    return done


def _cut(part: np.ndarray, rng: np.random.Generator, min_side: float,
         slant: float) -> tuple[np.ndarray, np.ndarray] | None:
    """Two convex pieces of ``part`` on either side of a wall across its longer extent.

    The wall's normal is the part's longer axis turned by up to ``slant`` [rad]; it passes at
    30-70 % of the extent. None if no try in twenty leaves both pieces ``min_side`` wide.
    """
    lo, hi = part.min(axis=0), part.max(axis=0)
    axis = 0 if hi[0] - lo[0] >= hi[1] - lo[1] else 1
    base = 0.0 if axis == 0 else np.pi / 2
    for _ in range(20):
        angle = base + rng.uniform(-slant, slant)
        normal = np.array([np.cos(angle), np.sin(angle)])
        proj = part @ normal
        offset = proj.min() + rng.uniform(0.3, 0.7) * (proj.max() - proj.min())
        pieces = _split_convex(part, normal, offset)
        if pieces is not None and all(_min_width(p) >= min_side for p in pieces):
            return pieces
    return None


def _split_convex(poly: np.ndarray, normal: np.ndarray,
                  offset: float) -> tuple[np.ndarray, np.ndarray] | None:
    """The two sides of convex ``poly`` along the line ``x . normal = offset``, both CCW."""
    side = poly @ normal - offset
    below, above = [], []
    n = len(poly)
    for i in range(n):
        p, q = poly[i], poly[(i + 1) % n]
        sp, sq = side[i], side[(i + 1) % n]
        (below if sp < 0 else above).append(p)
        if (sp < 0) != (sq < 0):
            cross = p + (q - p) * (sp / (sp - sq))
            below.append(cross)
            above.append(cross)
    if len(below) < 3 or len(above) < 3:
        return None
    return as_ccw(np.asarray(below)), as_ccw(np.asarray(above))


def _min_width(poly: np.ndarray) -> float:
    """Least width [m] of convex ``poly`` over the directions of its edges' normals."""
    edges = np.roll(poly, -1, axis=0) - poly
    length = np.linalg.norm(edges, axis=1)
    if length.min() < 0.5:                     # a sliver edge: no room for a wall with a door
        return 0.0
    normals = np.column_stack([-edges[:, 1], edges[:, 0]]) / length[:, None]
    proj = poly @ normals.T
    return float((proj.max(axis=0) - proj.min(axis=0)).min())


def _door_pairs(parts: list[np.ndarray], rng: np.random.Generator, extra: float,
                min_wall: float) -> list[tuple[int, int]]:
    """Room pairs that get a door.

    A random spanning tree of the rooms that share at least ``min_wall`` [m] of wall, plus
    each other such pair with probability ``extra``.
    """
    pairs = []
    for a in range(len(parts)):
        for b in range(a + 1, len(parts)):
            try:
                e0, e1 = shared_edge(parts[a], parts[b])
            except ValueError:
                continue
            if np.linalg.norm(e1 - e0) >= min_wall:
                pairs.append((a, b))
    order = rng.permutation(len(pairs))
    root = list(range(len(parts)))

    def find(i: int) -> int:
        while root[i] != i:
            root[i] = root[root[i]]
            i = root[i]
        return i

    chosen = []
    for k in order:
        a, b = pairs[k]
        ra, rb = find(a), find(b)
        if ra != rb:
            root[ra] = rb
            chosen.append((a, b))
        elif rng.random() < extra:
            chosen.append((a, b))
    return sorted(chosen)
