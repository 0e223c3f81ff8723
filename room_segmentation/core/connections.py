"""Room connections: where two rooms of the room map touch, a doorway or an open boundary.

Not a stage of the paper. The rooms of §3.3 partition the interior's free space, so at a
doorway the cells of the two rooms meet inside the opening, and through a wall they do not (its
busy stacks are in no room). A navigation stack that asks "which room is this point in?" also
wants the room graph: which rooms open into which, where, and how wide.

Only cells one can walk through count: those whose stack holds a run of at least
``PASSAGE_MIN_HEIGHT`` (1.4 m) of voxels without a point, standing on a voxel with points
(``Segmentation.free_height_map``). A wall's stack may still be in a room on the room map
(the interior free space above a lower ceiling reaches over it, or a thin oblique wall leaves
a column half free), and so may the unscanned inside of a cupboard up to the ceiling, but
neither holds such a run, so two rooms that touch only through them are not connected.

Each stretch of contact between two rooms (the cell edges with one room on either side, both
cells passable, joined where they share a corner) is one connection: the two room ids, the
width of the stretch (the largest distance between two of its edges' midpoints, plus one
cell) and its centre (the mean of those midpoints). Two doors between the same rooms are two
connections. A contact of one or two cell edges (0.18-0.36 m) is kept: a door seen half
through a scan hole can be that narrow on the room map; the width says how passable it is.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

PASSAGE_MIN_HEIGHT = 1.4
"""Least free height [m] of a cell one can walk through (a door is 2.0-2.1 m high)."""


@dataclass(frozen=True)
class Connection:
    """Two rooms that touch along one stretch of the room map.

    Attributes
    ----------
    rooms : (int, int)
        The two room ids, the smaller first.
    width_m : float [m]
        Length of the stretch: the largest distance between the midpoints of two of its cell
        edges, plus one cell.
    centre_xy : (2,) ndarray [m]
        Mean of the midpoints of its cell edges, in the plan of the z-up frame.
    """

    rooms: tuple[int, int]
    width_m: float
    centre_xy: np.ndarray


def room_connections(room_map: np.ndarray, origin_xy: np.ndarray, cell: float,
                     passable: np.ndarray | None = None) -> list[Connection]:
    """Every stretch of contact between two rooms of ``room_map``.

    Parameters
    ----------
    room_map : (nx, ny) int ndarray
        Room id per cell, -1 for none.
    origin_xy : (2,) float [m]
        Corner of cell (0, 0).
    cell : float [m]
        Cell edge length.
    passable : (nx, ny) bool ndarray, optional
        Cells one can walk through; None = every room cell.

    Returns
    -------
    list of Connection
        Sorted by room pair, then by the centre's x and y.
    """
    room_map = np.asarray(room_map)
    if passable is not None:
        room_map = np.where(passable, room_map, -1)
    pairs, mids = _contact_edges(room_map)
    out = []
    if len(pairs) == 0:
        return out
    keys, inverse = np.unique(pairs, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    for n, (a, b) in enumerate(keys.tolist()):
        edges = mids[inverse == n]
        for group in _stretches(edges):
            pts = edges[group]
            out.append(Connection((int(a), int(b)), float((_diameter(pts) + 1.0) * cell),
                                  np.asarray(origin_xy, float) + pts.mean(axis=0) * cell))
    out.sort(key=lambda c: (c.rooms, float(c.centre_xy[0]), float(c.centre_xy[1])))
    return out


def _contact_edges(room_map: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(E, 2) room pairs (smaller first) and (E, 2) midpoints [cells] of their shared edges."""
    pairs, mids = [], []
    for axis in (0, 1):
        a = room_map[:-1, :] if axis == 0 else room_map[:, :-1]
        b = room_map[1:, :] if axis == 0 else room_map[:, 1:]
        i, j = np.nonzero((a >= 0) & (b >= 0) & (a != b))
        la, lb = a[i, j], b[i, j]
        pairs.append(np.column_stack([np.minimum(la, lb), np.maximum(la, lb)]))
        # the edge between cell (i, j) and its neighbour along ``axis``, in corner units
        mid = np.column_stack([i + 1.0, j + 0.5]) if axis == 0 else \
            np.column_stack([i + 0.5, j + 1.0])
        mids.append(mid)
    return np.concatenate(pairs), np.concatenate(mids)


def _diameter(pts: np.ndarray) -> float:
    """Largest distance between two of ``pts`` (M, 2), over the vertices of their hull."""
    if len(pts) > 8:
        from scipy.spatial import ConvexHull

        pts = pts[ConvexHull(pts, qhull_options='QJ').vertices]   # QJ: collinear too
    if len(pts) < 2:
        return 0.0
    return float(np.sqrt(((pts[:, None] - pts[None]) ** 2).sum(-1)).max())


def _stretches(mids: np.ndarray) -> list[np.ndarray]:
    """Indices of ``mids`` grouped into stretches: unit edges joined where they share a corner.

    ``mids`` are the edges' midpoints [cells]: a vertical edge's x is whole and its y half,
    a horizontal edge's the other way round.
    """
    from scipy import sparse
    from scipy.sparse.csgraph import connected_components

    twice = np.rint(2 * mids).astype(np.int64)          # whole numbers: corners are even
    vertical = twice[:, 0] % 2 == 0
    step = np.where(vertical[:, None], [0, 1], [1, 0])
    ends = np.concatenate([twice - step, twice + step])   # (2E, 2) corners, doubled
    _, corner = np.unique(ends, axis=0, return_inverse=True)
    corner = corner.ravel()
    n_edges = len(mids)
    edge = np.concatenate([np.arange(n_edges)] * 2)
    graph = sparse.coo_matrix((np.ones(2 * n_edges), (edge, n_edges + corner)),
                              shape=(n_edges + corner.max() + 1,) * 2)
    _, label = connected_components(graph, directed=False)
    label = label[:n_edges]
    return [np.flatnonzero(label == k) for k in np.unique(label)]


def free_height_map(blocked: np.ndarray, voxel_size: float) -> np.ndarray:
    """(nx, ny) float32 [m]: each stack's longest run of open voxels standing on a blocked one.

    Parameters
    ----------
    blocked : (nx, ny, nz) bool ndarray
        Voxels holding points, or laid as floor: the occupancy before the vertical morphology
        of §3.1 (which frees the middle runs of a sparsely scanned wall as it frees table
        tops), with the floors the pipeline lays (``pipeline.lay_floors``).
    voxel_size : float [m]

    A run that reaches down to the bottom of the grid stands on nothing: the unscanned inside
    of a cupboard up to the ceiling, whose floor no scanner saw, is no passage.
    """
    nx, ny, nz = blocked.shape
    run = np.zeros((nx, ny), dtype=np.int32)
    grounded = np.zeros((nx, ny), dtype=bool)     # whether the current run stands on a voxel
    best = np.zeros_like(run)
    for k in range(nz):
        here = blocked[:, :, k]
        if k > 0:
            grounded = np.where(run == 0, blocked[:, :, k - 1], grounded)
        run = np.where(here, 0, run + 1)
        np.maximum(best, np.where(grounded & ~here, run, 0), out=best)
    return (best * voxel_size).astype(np.float32)
