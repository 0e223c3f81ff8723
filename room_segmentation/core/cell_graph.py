"""The interior cells of §3.3, the distance of Eq. (2) between them, and growth on their graph.

Both clustering variants (:mod:`.clustering`, :mod:`.merge_tree`) work on the 8-neighbour
graph of the interior cells weighted by Eq. (2), ``D = w_vis D_vis + w_eucl D_eucl + w_PF
D_PF``; both end by growing their seeds over all cells along shortest Eq. (2) paths
(multi-source Dijkstra), so labels never jump through walls, and by merging rooms smaller than
``min_room_area`` into their neighbour. No N x N matrix is ever built: every distance lives on
a sparse neighbourhood graph.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import csgraph

from .cells import neighbour_pairs, symmetric_graph
from .visibility import visibility_distance


@dataclass
class CellFeatures:
    """What Eq. (2) needs about the interior cells.

    Attributes
    ----------
    cells : (C, 2) int64
        Cell indices (i, j).
    xy : (C, 2) float64 [m]
        Cell centres.
    pf : (C,) float64 [m]
        2D PF map value.
    superpixel : (C,) int64
        Superpixel of each cell (index into ``visibility``).
    visibility : (S, T) bool or None
        Visibility vector per superpixel; None disables D_vis.
    top_z : (C,) int64 or None
        z index of each cell's top free voxel (§3.2); with ``busy``, enables the
        line-of-sight test between candidate rooms.
    busy : (nx, ny, nz) bool or None
        Busy voxels the sight lines are tested against.
    """

    cells: np.ndarray
    xy: np.ndarray
    pf: np.ndarray
    superpixel: np.ndarray
    visibility: np.ndarray | None
    top_z: np.ndarray | None = None
    busy: np.ndarray | None = None


def pair_distance(feat: CellFeatures, a: np.ndarray, b: np.ndarray, params) -> np.ndarray:
    """Eq. (2): ``D = w_vis D_vis + w_eucl D_eucl + w_PF D_PF`` for cell pairs (a, b).

    Parameters
    ----------
    feat : CellFeatures
    a, b : (E,) int ndarray
        Cell indices.
    params : SegmentationParams

    Returns
    -------
    (E,) float64 ndarray
        D_eucl in metres, D_PF in metres, D_vis in [0, 1] (Eq. (3)).
    """
    d = params.w_eucl * np.linalg.norm(feat.xy[a] - feat.xy[b], axis=1)
    d += params.w_pf * np.abs(feat.pf[a] - feat.pf[b])
    if feat.visibility is not None and params.w_vis > 0:
        sa, sb = feat.superpixel[a], feat.superpixel[b]
        diff = sa != sb
        dvis = np.zeros(len(a))
        if diff.any():
            dvis[diff] = visibility_distance(feat.visibility[sa[diff]],
                                             feat.visibility[sb[diff]])
        d += params.w_vis * dvis
    return d


def cell_graph(feat: CellFeatures, params):
    """The 8-neighbour cell graph weighted by Eq. (2), as a symmetric CSR matrix (C, C)."""
    a, b = neighbour_pairs(feat.cells)
    w = pair_distance(feat, a, b, params)
    return symmetric_graph(len(feat.cells), a, b, np.maximum(w, 1e-9))


def grow_clusters(graph, labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Give every cell the label of the cluster closest along Eq. (2) paths.

    Parameters
    ----------
    graph : (C, C) sparse matrix
        Eq. (2)-weighted cell graph.
    labels : (C,) int ndarray
        Seed label per cell, -1 for unlabelled cells.

    Returns
    -------
    grown : (C,) int64 ndarray
        Label per cell; -1 only for cells with no path to any seed.
    distance : (C,) float64 ndarray
        Path length to the chosen seed (0 for seeds, inf where unreachable).
    """
    seeds = np.nonzero(labels >= 0)[0]
    grown = np.full(len(labels), -1, dtype=np.int64)
    if len(seeds) == 0:
        return grown, np.full(len(labels), np.inf)
    dist, _, source = csgraph.dijkstra(graph, directed=False, indices=seeds,
                                       return_predecessors=True, min_only=True)
    ok = source >= 0
    grown[ok] = labels[source[ok]]
    return grown, dist


def grow_within(mask: np.ndarray, seeds: list[np.ndarray]) -> np.ndarray:
    """Seed per cell of ``mask``: the nearest along 8-neighbour paths within it (-1 unreached).

    :func:`grow_clusters` on the 2D cell image, with step lengths 1 and sqrt(2) cells; the
    clearance saddles and the junction fragments grow their parts with it.

    Parameters
    ----------
    mask : (nx, ny) bool ndarray
        Cells to grow over.
    seeds : list of (nx, ny) bool ndarray
        Seed k's cells (those outside ``mask`` are ignored).

    Returns
    -------
    (nx, ny) int64 ndarray
        Seed index per cell of ``mask``, -1 elsewhere and where no seed is reached.
    """
    cells = np.argwhere(mask)
    a, b = neighbour_pairs(cells)
    graph = symmetric_graph(len(cells), a, b, np.hypot(*(cells[a] - cells[b]).T))
    start = np.full(mask.shape, -1, dtype=np.int64)
    for k, seed in enumerate(seeds):
        start[seed & mask] = k
    out = np.full(mask.shape, -1, dtype=np.int64)
    out[mask], _ = grow_clusters(graph, start[mask])
    return out


def merge_small_clusters(graph, labels: np.ndarray, min_cells: int) -> np.ndarray:
    """Dissolve clusters with fewer than ``min_cells`` cells into their neighbours.

    Parameters
    ----------
    graph : (C, C) sparse matrix
    labels : (C,) int ndarray
        Label per cell (-1 allowed).
    min_cells : int

    Returns
    -------
    (C,) int64 ndarray
        Labels renumbered 0..K-1 (-1 kept where unreachable).
    """
    labels = labels.copy()
    graph = graph.tocsr()
    while True:
        ids, counts = np.unique(labels[labels >= 0], return_counts=True)
        small = ids[counts < min_cells]
        if len(small) == 0 or len(small) == len(ids):
            break
        # dissolve the smallest first so that chains of small pieces resolve sensibly
        victim = small[np.argmin(counts[counts < min_cells])]
        inside = np.flatnonzero(labels == victim)
        # paths from the other clusters enter the victim through its labelled neighbours, so
        # growing from those over the victim's cells alone gives the same labels
        ring = np.unique(graph[inside].indices)
        ring = ring[(labels[ring] >= 0) & (labels[ring] != victim)]
        if len(ring) == 0:
            labels[inside] = -1             # an island too small to be a room
            continue
        local = np.concatenate([inside, ring])
        seeds = np.concatenate([np.full(len(inside), -1), labels[ring]])
        grown, _ = grow_clusters(graph[local][:, local], seeds)
        labels[inside] = grown[:len(inside)]
    return relabel(labels)


def relabel(labels: np.ndarray) -> np.ndarray:
    """Renumber labels >= 0 to 0..K-1 in order of first appearance; keep -1."""
    out = np.full(len(labels), -1, dtype=np.int64)
    ok = labels >= 0
    if ok.any():
        _, first, inverse = np.unique(labels[ok], return_index=True, return_inverse=True)
        rank = np.argsort(np.argsort(first))
        out[ok] = rank[inverse]
    return out

