"""§3.3 extension: wide rooms split at the saddles of their wall clearance.

The merge tree of §3.3 (``merge_tree.cluster_persistence``) reads the PF map capped at
``pf_cap``: in rooms wider than about twice their height the anisotropic PF saturates at the
distance to the ceiling, and furniture lowers the stack maxima there (docs/method.md). The cap
keeps those dips from being taken for doorways, but it also makes every space wider than
``2 * pf_cap`` one plateau. Two wide rooms that meet through an opening wider than about
``2 * 0.8 * pf_cap`` = 2.4 m (0.8 is the merge tree's ``saddle_ratio``; an open-plan hall and the
room next to it through a 2.5 m gap, a hall and the end of a corridor) are then one component
at every level of the tree, and no saddle parts them.

This step looks at each room of the tree again, on its *wall clearance*: the 2D distance from
each cell to the nearest wall stack (a busy run at least ``wall_line_min_length`` tall, as the
wall lines use) or to floor outside every room. Low furniture is no obstacle for it, so it does not
dip where the PF does, and it is not capped, so a 6 m wide hall and a 7 m wide room keep peaks
of 3 and 3.5 m while the 2.5 m gap between them is a saddle at 1.25 m. On the merge tree of the
clearance within the room (upper level sets, as in §3.3), a child is *significant* where it
meets another when its peak is at least ``min_peak`` (``pf_cap``: narrower spaces show their
saddles in the capped PF already), exceeds the saddle by ``min_persistence`` and the saddle is at
most ``saddle_ratio`` times its peak (the opening at most that share of the room's inscribed
width). Two or more significant children become rooms of their own (the cells they had just
above the saddle); the rest of the room joins the nearest of them along paths within the room.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from .cell_graph import grow_within
from .interior import fill_enclosed_holes
from .merge_tree import first_maximum_positions

_EIGHT = np.ones((3, 3), dtype=bool)

MIN_WALL_EDGE_SHARE = 0.5
"""Least share of the rooms' edge cells within two cells of a wall stack for the step to act.

The clearance is meant as the distance to walls. In a scan so sparse that few stacks hold a
1 m busy run (one point in twenty of a tripod scan: 8 % of the edge), it is the distance to the
ragged edge of the interior instead, whose dents are no openings; the ROSE2 and ipa scans have
87-100 % (docs/method.md, "clearance saddles")."""


def wall_clearance(room_map: np.ndarray, walls: np.ndarray, voxel_size: float,
                   hole_area: float) -> np.ndarray:
    """Distance from every cell to the nearest wall stack or floor outside every room.

    Parameters
    ----------
    room_map : (nx, ny) int ndarray
        Room per cell, -1 outside.
    walls : (nx, ny) bool ndarray
        Wall stacks (``wall_lines.wall_columns``).
    voxel_size : float [m]
        Cell edge.
    hole_area : float [m2]
        Holes of the rooms (cells outside every room, enclosed by rooms, not touching the
        map's border) of at most this area are no obstacle unless they are wall: the floor
        under a cupboard or a scan shadow, not a wall.

    Returns
    -------
    (nx, ny) float64 ndarray [m]
        Clearance per cell (0 on obstacles).
    """
    inside = (np.asarray(room_map) >= 0)[:, :, None]
    filled = fill_enclosed_holes(inside, int(hole_area / voxel_size ** 2))[:, :, 0]
    return ndimage.distance_transform_edt(filled & ~walls) * voxel_size


def wall_edge_share(room_map: np.ndarray, walls: np.ndarray) -> float:
    """Share of the rooms' edge cells that lie within two cells of a wall stack.

    An edge cell is a room cell next to a cell outside every room; 1.0 when there is none.

    Parameters
    ----------
    room_map : (nx, ny) int ndarray
        Room per cell, -1 outside.
    walls : (nx, ny) bool ndarray
        Wall stacks.
    """
    inside = np.asarray(room_map) >= 0
    edge = inside & ndimage.binary_dilation(~inside, structure=_EIGHT)
    n = int(np.count_nonzero(edge))
    if n == 0:
        return 1.0
    near = ndimage.binary_dilation(walls, structure=_EIGHT, iterations=2)
    return float(np.count_nonzero(edge & near)) / n


def clearance_seeds(clearance: np.ndarray, mask: np.ndarray, step: float, saddle_ratio: float,
                    min_peak: float, min_persistence: float) -> list[np.ndarray]:
    """Significant maxima of ``clearance`` within ``mask``, on its merge tree (module docstring).

    Parameters
    ----------
    clearance : (h, w) float ndarray [m]
    mask : (h, w) bool ndarray
        One room's cells.
    step : float [m]
        Level spacing of the tree.
    saddle_ratio, min_peak, min_persistence : float
        Significance of a child at a saddle: peak >= ``min_peak`` [m], peak - saddle >=
        ``min_persistence`` [m] and saddle <= ``saddle_ratio`` * peak.

    Returns
    -------
    list of (h, w) bool ndarray
        The seed of each room found (its cells just above the saddle where it became one); empty
        when the room stays whole, otherwise at least two, disjoint.
    """
    values = np.where(mask, clearance, -np.inf)
    top = float(values.max()) if mask.any() else 0.0
    if top < min_peak:
        return []
    # per live component of the previous level: (peak, cell of the peak, holds seeds already)
    live: list[tuple[float, tuple, bool]] = []
    seeds: list[np.ndarray] = []
    prev = None
    for t in np.arange(top, 0.0, -step):
        lab, n = ndimage.label(values >= t, structure=_EIGHT)
        members: dict[int, list[int]] = {}
        for k, (_, cell, _) in enumerate(live):
            members.setdefault(int(lab[cell]), []).append(k)
        born = [c for c in range(1, n + 1) if c not in members]
        nxt = []
        if born:
            peaks = np.atleast_1d(ndimage.maximum(values, lab, np.arange(1, n + 1)))
            where = first_maximum_positions(values, lab, peaks)   # ties: the first, C order
            nxt = [(float(peaks[c - 1]), where[c - 1], False) for c in born]
        for ks in members.values():
            if len(ks) == 1:
                nxt.append(live[ks[0]])
                continue
            sig = [k for k in ks if live[k][2] or (
                live[k][0] >= min_peak and live[k][0] - t >= min_persistence
                and t <= saddle_ratio * live[k][0])]
            best = max(ks, key=lambda k: (live[k][2], live[k][0]))
            if len(sig) >= 2:
                seeds.extend(prev == prev[live[k][1]] for k in sig if not live[k][2])
                nxt.append((live[best][0], live[best][1], True))
            else:
                nxt.append(live[best])
        live, prev = nxt, lab
    return seeds


def split_at_clearance_saddles(room_map: np.ndarray, walls: np.ndarray, voxel_size: float,
                               saddle_ratio: float, min_peak: float, min_persistence: float,
                               hole_area: float) -> np.ndarray:
    """Rooms split at the significant saddles of their wall clearance (module docstring).

    Parameters
    ----------
    room_map : (nx, ny) int ndarray
        Room per cell, -1 outside (the rooms of §3.3).
    walls : (nx, ny) bool ndarray
        Wall stacks.
    voxel_size : float [m]
    saddle_ratio, min_peak, min_persistence : float
        See :func:`clearance_seeds`; ``saddle_ratio`` 0 leaves every room whole.
    hole_area : float [m2]
        See :func:`wall_clearance`.

    Returns
    -------
    (nx, ny) int32 ndarray
        Room per cell. The largest part of a split room keeps its id; the others get new ids
        above the largest one.
    """
    room = np.asarray(room_map).astype(np.int64).copy()
    if saddle_ratio <= 0 or not (room >= 0).any():
        return room.astype(np.int32)
    if wall_edge_share(room, walls) < MIN_WALL_EDGE_SHARE:
        return room.astype(np.int32)
    clearance = wall_clearance(room, walls, voxel_size, hole_area)
    next_id = int(room.max()) + 1
    boxes = ndimage.find_objects(room + 1)
    for label, box in enumerate(boxes):
        if box is None:
            continue
        mask = room[box] == label
        seeds = clearance_seeds(clearance[box], mask, voxel_size / 2.0, saddle_ratio, min_peak,
                                min_persistence)
        if len(seeds) < 2:
            continue
        owner = grow_within(mask, seeds)
        sizes = np.bincount(owner[owner >= 0], minlength=len(seeds))
        keep = int(np.argmax(sizes))
        part = room[box]                              # a view
        for k in range(len(seeds)):
            if k != keep:
                part[owner == k] = next_id
                next_id += 1
    return room.astype(np.int32)
