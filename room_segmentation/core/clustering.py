"""§3.3 Clustering of the 2D PF map into rooms.

Two variants share the distance of Eq. (2) and the final growth step (:mod:`.cell_graph`):

* ``'paper'`` (§3.3 as written, here): thresholds from the density peaks of the PF-value
  histogram; HDBSCAN with the distance of Eq. (2) on the cells above the highest peak; the
  leftover cells above the lowest peak are merged into the closest cluster by Eq. (2) or start
  a new one.
* ``'persistence'`` (our extension where §3.3 leaves freedom, :mod:`.merge_tree`, see
  docs/method.md): rooms are the significant maxima of the PF map, found on its merge tree
  (the level-set tree HDBSCAN builds from a density, with the PF value as the density); a
  doorway is a saddle. Free space far from every seed that is one space with none of them (a
  corridor born inside a room's component) is seeded too before the growth.

Both end by growing the clusters over all interior cells along shortest Eq. (2) paths on the
8-neighbour cell graph, so labels never jump through walls, and by merging rooms smaller than
``min_room_area`` into their neighbour; the persistence variant then splits dead-end passages
off the rooms they lead from (:mod:`.passages`).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy import ndimage
from scipy.sparse import csgraph
from scipy.spatial import cKDTree

from .cell_graph import (
    CellFeatures,
    cell_graph,
    grow_clusters,
    merge_small_clusters,
    pair_distance,
)
from .cells import neighbour_pairs, symmetric_graph
from .merge_tree import cluster_persistence
from .passages import split_dead_end_passages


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
        raw_pf = feat.pf
        if params.pf_cap > 0:
            feat = replace(feat, pf=np.minimum(feat.pf, params.pf_cap))
        graph = cell_graph(feat, params)
        labels = cluster_persistence(feat, graph, params, raw_pf)
    # isolated islands the growth could not reach become their own room
    if (labels < 0).any():
        n_comp, comp = csgraph.connected_components(graph, directed=False)
        orphan = labels < 0
        labels[orphan] = comp[orphan] + labels.max() + 1
    min_cells = max(1, int(round(params.min_room_area / params.voxel_size ** 2)))
    labels = merge_small_clusters(graph, labels, min_cells)
    if params.clustering != 'paper' and params.passage_width > 0:
        labels = split_dead_end_passages(feat.cells, labels, params.voxel_size,
                                         params.passage_width, params.passage_min_length,
                                         min_cells)
    return labels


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
