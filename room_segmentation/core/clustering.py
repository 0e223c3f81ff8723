"""§3.3 Clustering of the 2D PF map into rooms.

Two variants share the distance of Eq. (2) and the final growth step:

* ``'paper'`` (§3.3 as written): thresholds from the density peaks of the PF-value histogram;
  HDBSCAN with the distance of Eq. (2) on the cells above the highest peak; the leftover cells
  above the lowest peak are merged into the closest cluster by Eq. (2) or start a new one.
* ``'persistence'`` (our extension where §3.3 leaves freedom, see docs/method.md): rooms are the
  significant maxima of the PF map, found on its merge tree (the level-set tree HDBSCAN builds
  from a density, with the PF value as the density); a doorway is a saddle.

Both end by growing the clusters over all interior cells along shortest Eq. (2) paths on the
8-neighbour cell graph (multi-source Dijkstra), so labels never jump through walls, and by merging
rooms smaller than ``min_room_area`` into their neighbour. No N x N matrix is ever built: every
distance lives on a sparse neighbourhood graph.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy import ndimage
from scipy.sparse import csgraph
from scipy.spatial import cKDTree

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
    """

    cells: np.ndarray
    xy: np.ndarray
    pf: np.ndarray
    superpixel: np.ndarray
    visibility: np.ndarray | None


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


def histogram_peaks(values: np.ndarray, bins: int) -> np.ndarray:
    """Density peaks of the histogram of PF values (§3.3).

    The histogram is smoothed with a Gaussian of one bin; a peak is a bin higher than both
    neighbours (the first and last bins compare with one neighbour).

    Parameters
    ----------
    values : (C,) float ndarray [m]
    bins : int

    Returns
    -------
    (P,) float64 ndarray [m]
        PF values (bin centres) of the peaks, ascending. At least one.
    """
    hist, edges = np.histogram(values, bins=bins)
    smooth = ndimage.gaussian_filter1d(hist.astype(np.float64), 1.0, mode='constant')
    padded = np.concatenate([[-1.0], smooth, [-1.0]])
    is_peak = ((padded[1:-1] > padded[:-2]) & (padded[1:-1] >= padded[2:])
               & (padded[1:-1] > 0))
    centres = 0.5 * (edges[:-1] + edges[1:])
    peaks = centres[is_peak]
    if len(peaks) == 0:
        peaks = centres[[int(np.argmax(smooth))]]
    return peaks


def _radius_pairs(xy: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    pairs = cKDTree(xy).query_pairs(radius, output_type='ndarray')
    if len(pairs) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    return pairs[:, 0].astype(np.int64), pairs[:, 1].astype(np.int64)


def hdbscan_clusters(feat: CellFeatures, members: np.ndarray, params) -> np.ndarray:
    """HDBSCAN (ref. [17]) with the distance of Eq. (2) on a sparse neighbourhood graph.

    Only pairs closer than ``neighbourhood_radius`` carry a distance; HDBSCAN runs on each
    connected component of that graph (components share no distance, so they cannot be one
    cluster), with ``allow_single_cluster`` so a lone room stays one cluster. A component too
    small to hold two clusters of ``hdbscan_min_cluster_area`` is one cluster: it is a local
    maximum region of its own.

    Parameters
    ----------
    feat : CellFeatures
    members : (M,) int ndarray
        Cells to cluster.
    params : SegmentationParams

    Returns
    -------
    (M,) int64 ndarray
        Cluster id per member, -1 = noise.
    """
    import hdbscan

    out = np.full(len(members), -1, dtype=np.int64)
    if len(members) == 0:
        return out
    cell_area = params.voxel_size ** 2
    min_size = max(2, int(round(params.hdbscan_min_cluster_area / cell_area)))
    a, b = _radius_pairs(feat.xy[members], params.neighbourhood_radius)
    w = np.maximum(pair_distance(feat, members[a], members[b], params), 1e-9)
    graph = symmetric_graph(len(members), a, b, w)
    n_comp, comp = csgraph.connected_components(graph, directed=False)
    next_id = 0
    for c in range(n_comp):
        idx = np.nonzero(comp == c)[0]
        min_samples = min(params.hdbscan_min_samples, len(idx) - 1)
        sub = graph[idx][:, idx]
        degree = np.diff(sub.indptr)
        if len(idx) < 2 * min_size or degree.min() < min_samples:
            # a separate local-maximum region too small to hold two clusters (or too sparse
            # for mutual reachability): one cluster
            out[idx] = next_id
            next_id += 1
            continue
        model = hdbscan.HDBSCAN(metric='precomputed', min_cluster_size=min_size,
                                min_samples=min_samples, allow_single_cluster=True)
        labels = model.fit_predict(sub)
        good = labels >= 0
        out[idx[good]] = labels[good] + next_id
        next_id += int(labels.max()) + 1 if good.any() else 0
    return out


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
    while True:
        ids, counts = np.unique(labels[labels >= 0], return_counts=True)
        small = ids[counts < min_cells]
        if len(small) == 0 or len(small) == len(ids):
            break
        # dissolve the smallest first so that chains of small pieces resolve sensibly
        victim = small[np.argmin(counts[counts < min_cells])]
        seeds = labels.copy()
        seeds[labels == victim] = -1
        grown, _ = grow_clusters(graph, seeds)
        labels = np.where(labels == victim, grown, labels)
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


def cluster_paper(feat: CellFeatures, graph, params) -> np.ndarray:
    """§3.3 as written: histogram thresholds, HDBSCAN on Eq. (2), merging of leftovers.

    1. Histogram of PF values; its density peaks give two thresholds: ``t_high``, the peak of
       largest PF value ("first find rooms of larger size"), and ``t_low``, the peak of lowest
       PF value ("the lowest detected density maximum").
    2. HDBSCAN with Eq. (2) on the cells with PF >= t_high.
    3. Leftover cells with PF >= t_low join the closest cluster by Eq. (2) (path length on the
       cell graph); those farther than ``merge_distance`` form new clusters (one per connected
       group).
    4. All remaining cells join the closest cluster.

    Returns
    -------
    (C,) int64 ndarray
        Cluster per cell.
    """
    peaks = histogram_peaks(feat.pf, params.histogram_bins)
    t_high, t_low = float(peaks.max()), float(peaks.min())
    core = np.nonzero(feat.pf >= t_high)[0]
    labels = np.full(len(feat.pf), -1, dtype=np.int64)
    labels[core] = hdbscan_clusters(feat, core, params)
    if not (labels >= 0).any():
        labels[core] = 0
    grown, dist = grow_clusters(graph, labels)
    far = (labels < 0) & (feat.pf >= t_low) & ((dist > params.merge_distance) | (grown < 0))
    if far.any():
        idx = np.nonzero(far)[0]
        a, b = neighbour_pairs(feat.cells[idx])
        sub = symmetric_graph(len(idx), a, b, np.ones(len(a)))
        n_new, comp = csgraph.connected_components(sub, directed=False)
        labels[idx] = comp + labels.max() + 1
        grown, _ = grow_clusters(graph, labels)
    return grown


def cluster_persistence(feat: CellFeatures, graph, params) -> np.ndarray:
    """Rooms as the significant maxima of the PF map (merge tree of its upper level sets).

    The cells with PF >= t form connected components; lowering t from the maximum, components
    are born at PF maxima and merge at saddles (doorways). At a merge, a child component is
    *significant* when its peak exceeds the saddle by ``min_persistence`` and the saddle is
    below ``saddle_ratio`` times its peak, and it covers at least min_room_area / 4 at that
    level. Significant children whose peaks see the same space (D_vis of Eq. (3) between their
    top free voxels below ``vis_merge_threshold``) are one room narrowed by furniture, not two
    rooms behind a door: a lintel or a wall above a doorway hides one side's ceiling from the
    other (§3.2). When two or more such groups remain, each becomes a room seed (the cells it
    had just above the saddle). A component that never took part in a split is a seed as a
    whole. Seeds then grow along Eq. (2) paths.

    In rooms wider than about twice their height the anisotropic PF saturates at the distance
    to the ceiling, and there furniture lowers the stack maximum by its own height (the free
    space starts above it). ``cluster_cells`` therefore caps the PF at ``pf_cap`` before this
    step, so such dips inside large rooms are not mistaken for doorways.

    Returns
    -------
    (C,) int64 ndarray
        Cluster per cell.
    """
    s = params.voxel_size
    pf = feat.pf
    i0, j0 = feat.cells.min(axis=0)
    shape = tuple(feat.cells.max(axis=0) - (i0, j0) + 1)
    ii, jj = feat.cells[:, 0] - i0, feat.cells[:, 1] - j0
    image = np.full(shape, -np.inf)
    image[ii, jj] = pf
    cell_index = np.full(shape, -1, dtype=np.int64)
    cell_index[ii, jj] = np.arange(len(pf))
    step = s / 4.0
    levels = np.arange(pf.max(), pf.min() - step, -step)
    min_cells = max(1, int(round(params.min_room_area / 4.0 / s ** 2)))
    structure = np.ones((3, 3), dtype=bool)

    seeds = np.full(len(pf), -1, dtype=np.int64)
    n_seeds = 0
    prev_lab = None
    prev_peak = prev_area = prev_seeded = None
    for t in levels:
        lab, n = ndimage.label(image >= t, structure=structure)
        idx = np.arange(1, n + 1)
        area = ndimage.sum_labels(np.ones(shape), lab, idx)
        peak = ndimage.maximum(image, lab, idx)
        seeded = np.zeros(n + 1, dtype=bool)
        if prev_lab is not None and prev_peak is not None:
            n_prev = len(prev_peak)
            # a representative cell of every previous component -> its parent now
            reps = ndimage.maximum_position(image, prev_lab, np.arange(1, n_prev + 1))
            parent = np.array([lab[r] for r in reps], dtype=np.int64)
            counts = np.bincount(parent, minlength=n + 1)
            for c in np.nonzero(counts >= 2)[0]:
                children = np.nonzero(parent == c)[0]
                sig = [ch for ch in children
                       if prev_peak[ch] - t >= params.min_persistence
                       and t <= params.saddle_ratio * prev_peak[ch]
                       and prev_area[ch] >= min_cells]
                sig += _distinct_views(feat, [ch for ch in children if ch not in sig
                                              and prev_area[ch] >= min_cells
                                              and prev_peak[ch] - t >= step],
                                       sig, children, cell_index, reps, params)
                if len(sig) < 2:
                    continue
                groups = _see_each_other(feat, [cell_index[reps[ch]] for ch in sig], params)
                if groups.max() == 0:
                    continue  # they all see the same space: one room narrowed, not a door
                for g in range(int(groups.max()) + 1):
                    members = [sig[k] for k in np.nonzero(groups == g)[0]]
                    if any(prev_seeded[ch + 1] for ch in members):
                        continue
                    in_group = np.isin(prev_lab[ii, jj], np.asarray(members) + 1)
                    seeds[in_group & (seeds < 0)] = n_seeds
                    n_seeds += 1
                seeded[c] = True
            np.logical_or.at(seeded, parent, prev_seeded[1:])
        prev_lab, prev_peak, prev_area, prev_seeded = lab, peak, area, seeded
    # components that never split are rooms on their own
    if prev_lab is not None:
        for c in range(1, len(prev_peak) + 1):
            if not prev_seeded[c]:
                in_comp = prev_lab[ii, jj] == c
                seeds[in_comp & (seeds < 0)] = n_seeds
                n_seeds += 1
    grown, _ = grow_clusters(graph, seeds)
    return grown


def _distinct_views(feat: CellFeatures, weak: list[int], strong: list[int],
                    children: np.ndarray, cell_index: np.ndarray, reps, params) -> list[int]:
    """Children too shallow for the PF test that still see a space of their own.

    A narrow corridor's PF peak is barely above its doors' saddles, yet from its highest free
    voxels one sees along the corridor and not into the rooms (§3.2). A weak child whose D_vis
    to every other child exceeds ``vis_split_threshold`` counts as significant.

    Returns
    -------
    list of int
        The weak children to promote.
    """
    if feat.visibility is None or params.vis_split_threshold >= 1.0 or not weak:
        return []
    promoted = []
    for ch in weak:
        others = [o for o in children if o != ch]
        a = feat.visibility[feat.superpixel[np.full(len(others), cell_index[reps[ch]])]]
        b = feat.visibility[feat.superpixel[[cell_index[reps[o]] for o in others]]]
        if a[0].sum() == 0:
            continue
        if np.all(visibility_distance(a, b) > params.vis_split_threshold):
            promoted.append(ch)
    return promoted


def _see_each_other(feat: CellFeatures, cells: list[int], params) -> np.ndarray:
    """Group cells whose visibility vectors nearly agree (D_vis < ``vis_merge_threshold``).

    Parameters
    ----------
    feat : CellFeatures
    cells : list of int
        One representative cell per candidate room.
    params : SegmentationParams

    Returns
    -------
    (len(cells),) int64 ndarray
        Group id per cell, 0..G-1. Without visibility every cell is its own group. Two cells
        that see nothing at all are not grouped (no evidence).
    """
    n = len(cells)
    if feat.visibility is None or params.vis_merge_threshold <= 0:
        return np.arange(n, dtype=np.int64)
    vis = feat.visibility[feat.superpixel[np.asarray(cells)]]
    a, b = np.triu_indices(n, k=1)
    tot = vis[a].sum(axis=1) + vis[b].sum(axis=1)
    d = visibility_distance(vis[a], vis[b])
    close = (d < params.vis_merge_threshold) & (tot > 0)
    graph = symmetric_graph(n, a[close], b[close], np.ones(int(close.sum())))
    _, groups = csgraph.connected_components(graph, directed=False)
    return relabel(groups)


def cluster_cells(feat: CellFeatures, params) -> np.ndarray:
    """Room label per interior cell with the chosen variant (§3.3), small rooms merged.

    Parameters
    ----------
    feat : CellFeatures
    params : SegmentationParams

    Returns
    -------
    (C,) int64 ndarray
        Room id 0..K-1 per cell.
    """
    if params.clustering == 'paper':
        graph = cell_graph(feat, params)
        labels = cluster_paper(feat, graph, params)
    else:
        if params.pf_cap > 0:
            feat = replace(feat, pf=np.minimum(feat.pf, params.pf_cap))
        graph = cell_graph(feat, params)
        labels = cluster_persistence(feat, graph, params)
    # isolated islands the growth could not reach become their own room
    if (labels < 0).any():
        n_comp, comp = csgraph.connected_components(graph, directed=False)
        orphan = labels < 0
        labels[orphan] = comp[orphan] + labels.max() + 1
    min_cells = max(1, int(round(params.min_room_area / params.voxel_size ** 2)))
    return merge_small_clusters(graph, labels, min_cells)
