"""Junction fragments: small segments where rooms meet, given back to the rooms (after §3.3).

The merge tree of §3.3 seeds a room at every significant PF peak, and the growth along Eq. (2)
paths sends each cell to its nearest seed. Where two or three rooms meet (a doorway between two
rooms, the mouth of a corridor into a hall, the corner where a corridor bends), the PF can have
a small peak of its own, and the few square metres around it become a segment that takes a
piece of every room it touches. Such a piece is no room. A room that small (a closet, a
toilet) is closed by walls with a door or two in them, so most of its edge is wall; a junction
fragment lies open to the rooms around it along most of its edge.

A segment smaller than ``max_area`` that touches at least two other segments, with at least
``open_share`` of its edge cells next to other segments, is dissolved: each of its cells goes
to the touching room nearest to it along 8-neighbour paths through the fragments (so a doorway
fragment is cut where the rooms on either side are equally far). The paper has no such step;
its variant (``clustering='paper'``) never runs it.

Measured on the benchmark suites: docs/evaluation.md, the junction-fragment row of the change
table (section "Quality bars") and the table of its thresholds below it.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from .cell_graph import grow_within


def edge_census(room_map: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """How each segment's edge meets the rest of the map (4-neighbours).

    Parameters
    ----------
    room_map : (nx, ny) int ndarray
        Segment per cell, -1 outside every segment.

    Returns
    -------
    edge_cells : (K,) int64 ndarray
        Per segment id 0..K-1 (K = max id + 1), its cells with a 4-neighbour outside it (the
        map's border counts as outside).
    open_cells : (K,) int64 ndarray
        Of those, the cells with a 4-neighbour in another segment.
    neighbours : (K,) int64 ndarray
        The number of other segments it has 4-neighbours in.
    """
    room = np.asarray(room_map)
    k = int(room.max()) + 1 if (room >= 0).any() else 0
    padded = np.pad(room, 1, constant_values=-1)
    centre = padded[1:-1, 1:-1]
    on_edge = np.zeros(room.shape, dtype=bool)
    touching = np.zeros(room.shape, dtype=bool)
    pairs = [np.zeros((0, 2), dtype=np.int64)]
    for other in (padded[:-2, 1:-1], padded[2:, 1:-1], padded[1:-1, :-2], padded[1:-1, 2:]):
        differs = (centre >= 0) & (other != centre)
        on_edge |= differs
        touch = differs & (other >= 0)
        touching |= touch
        pairs.append(np.stack([centre[touch], other[touch]], axis=1).astype(np.int64))
    segment_pairs = np.unique(np.concatenate(pairs), axis=0)
    return (np.bincount(centre[on_edge], minlength=k).astype(np.int64),
            np.bincount(centre[touching], minlength=k).astype(np.int64),
            np.bincount(segment_pairs[:, 0], minlength=k).astype(np.int64))


def junction_fragments(room_map: np.ndarray, voxel_size: float, max_area: float,
                       open_share: float) -> list[int]:
    """Segments smaller than ``max_area`` that lie open to at least two other segments.

    Parameters
    ----------
    room_map : (nx, ny) int ndarray
        Segment per cell, -1 outside.
    voxel_size : float [m]
        Cell edge.
    max_area : float [m2]
        Segments of at least this floor area are rooms whatever they touch.
    open_share : float
        Least share of the segment's edge cells that have a 4-neighbour in another segment
        (the rest face walls, clutter or unlabelled floor).

    Returns
    -------
    list of int
        Ids of the fragments, ascending.
    """
    room = np.asarray(room_map)
    if max_area <= 0 or not (room >= 0).any():
        return []
    area = np.bincount(room[room >= 0]) * voxel_size ** 2
    edge_cells, open_cells, neighbours = edge_census(room)
    small = (area > 0) & (area < max_area)
    is_open = open_cells >= open_share * np.maximum(edge_cells, 1)
    return [int(a) for a in np.flatnonzero(small & (neighbours >= 2) & is_open)]


def dissolve_junction_fragments(room_map: np.ndarray, voxel_size: float, max_area: float,
                                open_share: float) -> np.ndarray:
    """The room map with its junction fragments given to the rooms around them.

    Parameters
    ----------
    room_map : (nx, ny) int ndarray
        Segment per cell, -1 outside (after the splits of §3.3).
    voxel_size : float [m]
    max_area : float [m2]
        See :func:`junction_fragments`; 0 leaves the map as it is.
    open_share : float
        See :func:`junction_fragments`.

    Returns
    -------
    (nx, ny) int32 ndarray
        Room per cell, ids renumbered 0..K-1 in the order of the old ids. A fragment that
        touches no other room (only other fragments) keeps its cells.
    """
    room = np.asarray(room_map).astype(np.int64).copy()
    fragments = junction_fragments(room, voxel_size, max_area, open_share)
    if not fragments:
        return room.astype(np.int32)
    inside = np.isin(room, fragments)
    ring = ndimage.binary_dilation(inside, structure=np.ones((3, 3), bool))
    ring &= ~inside & (room >= 0)
    mask = inside | ring
    owners = np.unique(room[ring])
    seeds = [ring & (room == r) for r in owners]
    grown = grow_within(mask, seeds)
    reached = inside & (grown >= 0)
    room[reached] = owners[grown[reached]]
    ids = np.unique(room[room >= 0])
    return np.where(room >= 0, np.searchsorted(ids, room), -1).astype(np.int32)
