"""Ready-made building layouts: two rooms, corridor office buildings (Manhattan or not), demo.

All generators are deterministic for a given seed (``numpy.random.default_rng``).
"""

from __future__ import annotations

import numpy as np

from .geometry import as_ccw, distance_to_boundary, offset_polygon, points_in_polygon
from .layout import Ceiling, Furniture, Layout, Room

CLUTTER_LEVELS = ('none', 'light', 'normal', 'heavy')


def two_room_layout(width: float = 8.0, depth: float = 5.0, split: float = 0.5,
                    height: float = 2.7, wall_thickness: float = 0.2,
                    windows: bool = True) -> Layout:
    """Two rooms side by side (x split at ``split * width``) joined by one door.

    Room 0 is the west room, room 1 the east room; both are ``depth`` [m] deep.
    """
    xs = split * width
    rooms = [Room(np.array([[0, 0], [xs, 0], [xs, depth], [0, depth]], float),
                  Ceiling(height), 'west'),
             Room(np.array([[xs, 0], [width, 0], [width, depth], [xs, depth]], float),
                  Ceiling(height), 'east')]
    layout = Layout(rooms, outline=np.array([[0, 0], [width, 0], [width, depth], [0, depth]],
                                            float), wall_thickness=wall_thickness)
    layout.add_door(0, 1, along=0.3)
    if windows:
        for i in (0, 1):
            layout.add_exterior_opening(i, 0, along=0.5)
    return layout


def office_building(seed: int = 0, n_north: int = 3, n_south: int = 2,
                    room_width: tuple[float, float] = (3.5, 5.5),
                    room_depth: tuple[float, float] = (4.0, 5.5),
                    corridor_width: float = 1.8, slant_deg: float = 0.0,
                    curved_end: float = 0.0, yaw_deg: float = 0.0, sloped: bool = False,
                    clutter: str = 'normal', wall_thickness: float = 0.2,
                    connecting_doors: float = 0.2) -> Layout:
    """Rooms on both sides of a straight corridor, one door from each room to the corridor.

    Parameters
    ----------
    seed : int
    n_north, n_south : int
        Rooms north and south of the corridor (``n_south`` may be 0).
    room_width, room_depth : (min, max) [m]
        Ranges the room sizes are drawn from.
    corridor_width : float [m]
    slant_deg : float [deg]
        Interior dividing walls are turned by ``slant_deg`` from the perpendicular to the
        corridor (parallel on each side), so walls meet at 90 - slant_deg degrees; 0 = Manhattan.
    curved_end : float [m]
        Bulge of a circular east facade (0 = straight).
    yaw_deg : float [deg]
        Rotation of the whole building.
    sloped : bool
        Tilted ceilings in the rooms (the corridor stays flat and lower).
    clutter : str
        One of ``CLUTTER_LEVELS``.
    connecting_doors : float in [0, 1]
        Probability of a door between two neighbouring rooms on the same side.
    """
    if clutter not in CLUTTER_LEVELS:
        raise ValueError(f'clutter must be one of {CLUTTER_LEVELS}, got {clutter!r}')
    if n_north < 1 or n_south < 0:
        raise ValueError('need n_north >= 1 and n_south >= 0')
    rng = np.random.default_rng(seed)
    slant = np.tan(np.deg2rad(slant_deg))
    d_south = rng.uniform(*room_depth) if n_south else 0.0
    d_north = rng.uniform(*room_depth)
    y0, y1 = d_south, d_south + corridor_width
    top = y1 + d_north
    # dividers on a side are parallel, so every room is a parallelogram except the last one,
    # which loses slant * depth at its far end: it is drawn that much wider
    widths_n = rng.uniform(room_width[0], room_width[1], n_north)
    widths_n[-1] += slant * d_north
    length = float(widths_n.sum())
    widths_s = _split_length(length, n_south, room_width[0] + slant * d_south, rng) \
        if n_south else np.zeros(0)

    arc = _Arc(length, top, curved_end) if curved_end > 0 else None
    rooms: list[Room] = []
    corridor = Room(_strip(0.0, length, y0, y1, arc), Ceiling(2.45), 'corridor')
    rooms.append(corridor)
    north = _side_rooms(widths_n, y1, top, slant, arc, 'north', rng, sloped)
    south = _side_rooms(widths_s, 0.0, y0, slant, arc, 'south', rng, sloped)
    rooms += north + south
    outline = _strip(0.0, length, 0.0, top, arc)
    layout = Layout(rooms, outline=outline, wall_thickness=wall_thickness, yaw_deg=yaw_deg)

    for i in range(1, len(rooms)):
        layout.add_door(i, 0, along=rng.uniform(0.1, 0.9))
    for group in (range(1, 1 + len(north)), range(1 + len(north), len(rooms))):
        ids = list(group)
        for a, b in zip(ids[:-1], ids[1:]):
            if rng.random() < connecting_doors:
                layout.add_door(a, b, along=rng.uniform(0.2, 0.8))
    add_windows(layout, rng, range(1, len(rooms)))
    furnish(layout, rng, clutter)
    return layout


def _split_length(length: float, n: int, min_width: float,
                  rng: np.random.Generator) -> np.ndarray:
    w = rng.uniform(1.0, 2.0, n)
    w = w / w.sum() * length
    if w.min() < min_width:
        w = np.full(n, length / n)
    return w


class _Arc:
    """A circular east facade through (L, 0), (L + b, H / 2), (L, H)."""

    def __init__(self, length: float, height: float, bulge: float) -> None:
        self.length, self.height, self.bulge = length, height, bulge
        self.radius = ((height / 2) ** 2 + bulge ** 2) / (2 * bulge)
        self.cx = length + bulge - self.radius

    def x(self, y: np.ndarray) -> np.ndarray:
        return self.cx + np.sqrt(self.radius ** 2 - (np.asarray(y) - self.height / 2) ** 2)

    def points(self, ya: float, yb: float) -> np.ndarray:
        """Arc vertices from y = ya to y = yb (inclusive), about 0.4 m apart."""
        n = max(2, int(np.ceil(abs(yb - ya) / 0.4)) + 1)
        y = np.linspace(ya, yb, n)
        return np.column_stack([self.x(y), y])


def _strip(x0: float, x1: float, ya: float, yb: float, arc: _Arc | None) -> np.ndarray:
    """Polygon of the strip x0 <= x <= x1 (or the arc), ya <= y <= yb."""
    east = arc.points(ya, yb) if arc is not None else np.array([[x1, ya], [x1, yb]])
    return as_ccw(np.vstack([[[x0, ya]], east, [[x0, yb]]]))


def _side_rooms(widths: np.ndarray, ya: float, yb: float, slant: float, arc: _Arc | None,
                side: str, rng: np.random.Generator, sloped: bool) -> list[Room]:
    """Rooms between y = ya and y = yb, west to east, with parallel slanted dividers."""
    depth = yb - ya
    xs = np.concatenate([[0.0], np.cumsum(widths)])
    shifts = np.zeros(len(xs))
    for k in range(1, len(xs) - 1):
        shifts[k] = slant * depth
    if side == 'south':                                  # the corridor side is yb
        bottom = xs + shifts
        topx = xs
    else:
        bottom = xs
        topx = xs + shifts
    rooms = []
    for k in range(len(widths)):
        last = k == len(widths) - 1
        west = np.array([[bottom[k], ya], [topx[k], yb]])
        if last and arc is not None:
            east = arc.points(yb, ya)
        else:
            east = np.array([[topx[k + 1], yb], [bottom[k + 1], ya]])
        poly = as_ccw(np.vstack([west[:1], east[::-1], west[1:]]))
        rooms.append(Room(poly, room_ceiling(poly, rng, sloped), f'{side} {k}'))
    return rooms


def room_ceiling(poly: np.ndarray, rng: np.random.Generator, sloped: bool) -> Ceiling:
    """The ceiling of a room whose outline is ``poly`` : (K, 2) [m].

    Flat and 2.6-3.0 m high, or (``sloped``) tilted by 6-14 degrees in a random direction and
    at least 2.4 m above the floor everywhere over the room.
    """
    if not sloped:
        return Ceiling(float(rng.uniform(2.6, 3.0)))
    slope = float(rng.uniform(6.0, 14.0))
    direction = float(rng.uniform(0.0, 360.0))
    from .geometry import centroid

    d = np.array([np.cos(np.deg2rad(direction)), np.sin(np.deg2rad(direction))])
    lowest = float(((poly - centroid(poly)) @ d).min())
    height = max(2.7, 2.4 - np.tan(np.deg2rad(slope)) * lowest)
    return Ceiling(height, slope, direction)


def add_windows(layout: Layout, rng: np.random.Generator, rooms) -> None:
    """Windows in the exterior walls of ``rooms`` (room ids).

    Each exterior wall of at least 2.5 m gets one with probability 0.8, 1.0-1.6 m wide.
    """
    for i in rooms:
        p = as_ccw(layout.rooms[i].polygon)
        for e in layout.exterior_edges(i):
            length = np.linalg.norm(p[(e + 1) % len(p)] - p[e])
            if length >= 2.5 and rng.random() < 0.8:
                layout.add_exterior_opening(i, e, along=rng.uniform(0.2, 0.8),
                                            width=float(rng.uniform(1.0, 1.6)))


# ------------------------------------------------------------------------------------------
# Furniture
# ------------------------------------------------------------------------------------------
_WALL_ITEMS = {                     # kind, (width, depth, height); height 0 = to the ceiling
    'shelf': ('shelf', (1.0, 0.4, 1.9)),
    'cupboard': ('box', (1.2, 0.6, 0.0)),
    'sideboard': ('box', (1.6, 0.5, 0.9)),
    'bed': ('box', (2.0, 1.4, 0.5)),
}
_FREE_ITEMS = {
    'table': ('table', (1.4, 0.8, 0.75)),
    'chair': ('chair', (0.45, 0.45, 0.9)),
    'crate': ('box', (0.6, 0.6, 0.6)),
}
_CLUTTER_COUNTS = {'none': (0, 0), 'light': (1, 2), 'normal': (2, 4), 'heavy': (6, 10)}


def furnish(layout: Layout, rng: np.random.Generator, clutter: str = 'normal') -> None:
    """Add furniture to every room but the corridor (room 0) according to ``clutter``.

    Wall items (shelves, cupboards up to the ceiling, sideboards) stand against a wall; tables,
    chairs and crates stand freely; nothing is placed in front of a door.
    """
    n_wall, n_free = _CLUTTER_COUNTS[clutter]
    footprints = layout.footprints()
    for i, fp in enumerate(footprints):
        if layout.rooms[i].name == 'corridor':
            continue
        placed: list[np.ndarray] = []
        for _ in range(n_wall):
            name = rng.choice(['shelf', 'cupboard', 'sideboard', 'shelf', 'bed'])
            _place_wall_item(layout, fp, _WALL_ITEMS[name], placed, rng)
        for _ in range(n_free):
            name = rng.choice(['table', 'chair', 'chair', 'crate'])
            _place_free_item(layout, fp, _FREE_ITEMS[name], placed, rng)


def _item_ok(layout: Layout, fp: np.ndarray, centre: np.ndarray, size, yaw: float,
             placed: list[np.ndarray]) -> np.ndarray | None:
    a = np.deg2rad(yaw)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * np.array(size[:2]) / 2.0
    corners = corners @ rot.T + centre
    inner = offset_polygon(fp, 0.02)
    if not points_in_polygon(corners, inner).all():
        return None
    for o in layout.openings:
        if np.linalg.norm(o.centre - centre) < o.width / 2 + max(size[:2]) / 2 + 0.9:
            return None
    radius = np.hypot(*size[:2]) / 2.0
    for other in placed:
        if np.linalg.norm(other[:2] - centre) < radius + other[2] + 0.1:
            return None
    return np.array([centre[0], centre[1], radius])


def _place_wall_item(layout: Layout, fp: np.ndarray, spec, placed, rng) -> None:
    kind, size = spec
    p = as_ccw(fp)
    for _ in range(30):
        e = rng.integers(len(p))
        a, b = p[e], p[(e + 1) % len(p)]
        length = np.linalg.norm(b - a)
        if length < size[0] + 0.3:
            continue
        u = (b - a) / length
        n = np.array([-u[1], u[0]])
        s = rng.uniform(size[0] / 2 + 0.1, length - size[0] / 2 - 0.1)
        centre = a + s * u + n * (size[1] / 2 + 0.03)
        yaw = float(np.rad2deg(np.arctan2(u[1], u[0])))
        ok = _item_ok(layout, fp, centre, size, yaw, placed)
        if ok is not None:
            placed.append(ok)
            layout.furniture.append(Furniture(kind, centre, size, yaw))
            return


def _place_free_item(layout: Layout, fp: np.ndarray, spec, placed, rng) -> None:
    kind, size = spec
    lo, hi = fp.min(axis=0), fp.max(axis=0)
    for _ in range(30):
        centre = lo + rng.random(2) * (hi - lo)
        if not points_in_polygon(centre[None], fp)[0]:
            continue
        if distance_to_boundary(centre[None], fp)[0] < 0.6:
            continue
        yaw = float(rng.uniform(0, 360))
        ok = _item_ok(layout, fp, centre, size, yaw, placed)
        if ok is not None:
            placed.append(ok)
            layout.furniture.append(Furniture(kind, centre, size, yaw))
            return
