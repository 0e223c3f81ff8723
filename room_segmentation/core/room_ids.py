"""Room ids carried from one segmentation of a growing map to the next (ours, not in the paper).

The pipeline numbers the rooms 0, 1, ... in the order the merge tree of §3.3 finds them, so a
map segmented again after it has grown (a robot's SLAM map, a bag replayed) can give the same
room another id, and whatever a user attached to "room 3" moves to another room. Here each
room of the new result takes the id of the room of the previous result it overlaps on the
floor, where that overlap covers at least ``min_share`` of the smaller of the two rooms; pairs
are taken largest overlap first, so each id goes to one room at most:

* a room that grew (the map reached more of it) keeps its id;
* a room split in two gives its id to the larger part; the other is a new room;
* rooms merged into one give it the id of the one it overlaps most;
* a new room, or one that matches nothing, takes the smallest id used by no room of either
  result, so an id that just vanished is not handed on at once.

The floor is compared on the new result's room-map cells, looked up in the previous result's
room map at 1 m above the new storey's floor (so the storeys of a building are told apart).
The previous result may also be a labelled cloud (:class:`LabelledCloud`: an earlier scan's
points with the room ids a run gave them, as ``segment --output`` writes them); its points
within the new storey's heights give each plan cell the id most of them carry.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .result import BuildingSegmentation, Segmentation

LOOKUP_HEIGHT = 1.0
"""Height [m] above a storey's grid bottom (its floor) at which its cells are looked up in the
previous result."""


@dataclass(frozen=True)
class LabelledCloud:
    """An earlier result as labelled points: what ``segment --output`` keeps of a run.

    Attributes
    ----------
    points : (N, 3) float ndarray [m]
        z up.
    labels : (N,) int ndarray
        Room id per point, -1 = none.
    """

    points: np.ndarray
    labels: np.ndarray

    def __post_init__(self):
        if self.points.ndim != 2 or self.points.shape[1] != 3 or len(self.points) != len(
                self.labels):
            raise ValueError(f'a labelled cloud needs (N, 3) points and N labels, got'
                             f' {self.points.shape} and {np.shape(self.labels)}')

    def room_map(self, cell: float, z_low: float = -np.inf, z_high: float = np.inf
                 ) -> tuple[np.ndarray, np.ndarray]:
        """Plan cells (``cell`` [m]), each with the room most of its points in z_low..z_high carry.

        Returns
        -------
        keys : (K, 2) int64 ndarray
            Cell indices (floor(x / cell), floor(y / cell)), sorted.
        rooms : (K,) int64 ndarray
        """
        z = self.points[:, 2]
        use = (self.labels >= 0) & (z >= z_low) & (z <= z_high) & np.isfinite(z)
        ij = np.floor(self.points[use, :2] / cell).astype(np.int64)
        pairs, counts = np.unique(np.column_stack([ij, self.labels[use]]), axis=0,
                                  return_counts=True)
        order = np.lexsort((-counts, pairs[:, 1], pairs[:, 0]))   # per cell, most points first
        pairs = pairs[order]
        first = np.ones(len(pairs), dtype=bool)
        first[1:] = np.any(pairs[1:, :2] != pairs[:-1, :2], axis=1)
        return pairs[first, :2], pairs[first, 2]

    def rooms_at(self, xy: np.ndarray, cell: float, z_low: float, z_high: float) -> np.ndarray:
        """(M,) the room of the plan cell of each of ``xy`` : (M, 2) [m] (-1: none)."""
        keys, rooms = self.room_map(cell, z_low, z_high)
        out = np.full(len(xy), -1, dtype=np.int64)
        if len(keys) == 0:
            return out
        ij = np.floor(np.asarray(xy) / cell).astype(np.int64)
        lo = np.minimum(keys.min(axis=0), ij.min(axis=0))
        span = np.maximum(keys.max(axis=0), ij.max(axis=0)) - lo + 1
        flat_keys = (keys[:, 0] - lo[0]) * span[1] + (keys[:, 1] - lo[1])
        flat = (ij[:, 0] - lo[0]) * span[1] + (ij[:, 1] - lo[1])
        at = np.searchsorted(flat_keys, flat)
        hit = at < len(flat_keys)
        hit[hit] = flat_keys[at[hit]] == flat[hit]
        out[hit] = rooms[at[hit]]
        return out

    def areas(self, cell: float) -> dict[int, float]:
        """Room id -> its floor [m2]: the plan cells where most points carry it."""
        _, rooms = self.room_map(cell)
        ids, counts = np.unique(rooms, return_counts=True)
        return {int(i): float(c) * cell * cell for i, c in zip(ids, counts)}


def carry_room_ids(previous: BuildingSegmentation | LabelledCloud | None,
                   current: BuildingSegmentation, min_share: float = 0.5
                   ) -> BuildingSegmentation:
    """``current`` with its room ids carried over from ``previous`` where the rooms overlap.

    Parameters
    ----------
    previous : BuildingSegmentation, LabelledCloud or None
        The last result, in the same frame (None: ``current`` is returned as it is).
    current : BuildingSegmentation
        The new result.
    min_share : float in (0, 1]
        Least overlap, as a share of the smaller room's floor area, for a room to keep an id.

    Returns
    -------
    BuildingSegmentation
        ``current`` with every room id (labels, room maps, rooms) renumbered; ids stay unique
        across the storeys.

    Raises
    ------
    ValueError
        ``min_share`` outside (0, 1].
    """
    if not 0.0 < min_share <= 1.0:
        raise ValueError(f'min_share must be a number in (0, 1], got {min_share!r}')
    if previous is None or not current.results:
        return current
    if isinstance(previous, LabelledCloud):
        old_area = previous.areas(current.results[0][1].grid.voxel_size)
    elif previous.results:
        old_area = {r.room_id: r.area_m2 for r in previous.rooms}
    else:
        return current
    shared, new_area = _overlaps(previous, current)
    ids: dict[int, int] = {}
    taken: set[int] = set()
    for area, new, old in sorted(((a, n, o) for (n, o), a in shared.items()),
                                 key=lambda t: (-t[0], t[1], t[2])):
        smaller = min(new_area[new], old_area.get(old, 0.0))
        if new in ids or old in taken or smaller <= 0 or area < min_share * smaller:
            continue
        ids[new] = old
        taken.add(old)
    used = taken | set(old_area)
    fresh = (k for k in range(10 ** 9) if k not in used)
    for room in current.rooms:
        if room.room_id not in ids:
            ids[room.room_id] = next(fresh)
    return BuildingSegmentation(
        [None if seg is None else renumbered(seg, ids) for seg in current.storeys],
        current.levels, dict(current.errors))


def _overlaps(previous: BuildingSegmentation | LabelledCloud, current: BuildingSegmentation
              ) -> tuple[dict[tuple[int, int], float], dict[int, float]]:
    """Floor [m2] shared by each (new room, old room) pair, and the floor of each new room."""
    shared: dict[tuple[int, int], float] = {}
    new_area: dict[int, float] = {}
    for _, seg in current.results:
        cells = np.argwhere(seg.room_map >= 0)
        if len(cells) == 0:
            continue
        cell_area = seg.grid.voxel_size ** 2
        new = seg.room_map[cells[:, 0], cells[:, 1]]
        ids, counts = np.unique(new, return_counts=True)
        new_area.update({int(i): float(c) * cell_area for i, c in zip(ids, counts)})
        xy = seg.grid.cell_centres_xy(cells)
        if isinstance(previous, LabelledCloud):          # its points at this storey's heights
            bottom = float(seg.grid.origin[2])
            old = previous.rooms_at(xy, seg.grid.voxel_size, bottom,
                                    bottom + seg.grid.shape[2] * seg.grid.voxel_size)
        else:
            old = _previous_rooms(previous, xy, float(seg.grid.origin[2]) + LOOKUP_HEIGHT)
        both = old >= 0
        found, counts = np.unique(np.column_stack([new[both], old[both]]), axis=0,
                                  return_counts=True)
        shared.update({(int(n), int(o)): float(c) * cell_area
                       for (n, o), c in zip(found, counts)})
    return shared, new_area


def _previous_rooms(previous: BuildingSegmentation, xy: np.ndarray, z: float) -> np.ndarray:
    """(M,) the previous result's room at ``xy`` : (M, 2) [m] and height ``z`` [m], or -1.

    Its storey is the one ``z`` falls in, and ``z`` must lie within that storey's grid: a
    single-storey result says nothing about the storey above it.
    """
    out = np.full(len(xy), -1, dtype=np.int64)
    k = previous.storey_of_height(z)
    seg = previous.storeys[k] if k < len(previous.storeys) else None
    if seg is None:
        return out
    bottom = float(seg.grid.origin[2])
    if not bottom <= z <= bottom + seg.grid.shape[2] * seg.grid.voxel_size:
        return out
    return seg.room_at(xy).astype(np.int64)


def renumbered(seg: Segmentation, ids: dict[int, int]) -> Segmentation:
    """``seg`` with room id r renamed ``ids[r]`` (labels, room map, rooms sorted by id).

    ``ids`` must name every room of ``seg``; ids it does not name become -1.
    """
    top = max(max(ids, default=-1), int(seg.room_map.max(initial=-1)),
              int(seg.labels.max(initial=-1))) + 1
    table = np.full(top + 1, -1, dtype=np.int32)          # the last slot maps -1 to -1
    for old, new in ids.items():
        table[old] = new
    rooms = sorted((dataclasses.replace(r, room_id=ids[r.room_id]) for r in seg.rooms),
                   key=lambda r: r.room_id)
    return dataclasses.replace(seg, labels=table[seg.labels], room_map=table[seg.room_map],
                               rooms=rooms)
