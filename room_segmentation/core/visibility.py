"""§3.2 Visibility between the highest free voxels of the stacks, and D_vis of Eq. (3).

The paper compares every voxel's visibility vector with every other's. On a real floor that is
tens of thousands of stacks, so an all-pairs cast (N^2 rays, an N x N matrix) is out of the
question. We keep the definition and make it near-linear in two ways (see docs/method.md):

* superpixels: the interior cells are cut into connected pieces of at most
  ``superpixel_size`` x ``superpixel_size`` metres; all cells of a piece share the visibility
  vector of its representative (the top free voxel of its highest-PF cell);
* sampled targets: V_i(p) is measured against ``visibility_targets`` targets spread evenly over
  the interior by farthest-point sampling, not against every voxel; targets farther than
  ``visibility_range`` count as not visible.

Cost: (#superpixels) x (#targets in range) rays of at most range / (s/2) samples each, chunked
so that memory stays bounded.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csgraph

from .cells import neighbour_pairs, symmetric_graph
from .free_space import highest_layer, lowest_layer
from .interior import busy_below_above


def top_free_voxels(interior: np.ndarray, busy: np.ndarray | None = None
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The highest interior free voxel of every stack (§3.2), under its ceiling.

    Interior space can continue above a low ceiling when a neighbouring room is higher (the
    enclosure of Eq. (1) holds there: busy below, walls of the higher rooms around). A ray
    from up there flies over every wall, so when ``busy`` is given the highest interior voxel
    *that has a busy voxel above it* is taken; stacks with none keep their highest voxel.

    Parameters
    ----------
    interior : (nx, ny, nz) bool ndarray
    busy : (nx, ny, nz) bool ndarray, optional

    Returns
    -------
    cells : (C, 2) int64 ndarray
        (i, j) of the stacks that hold interior voxels, in C order.
    top_z : (C,) int64 ndarray
        z index of the highest interior voxel of each of those stacks.
    """
    has = interior.any(axis=2)
    top = highest_layer(interior)
    if busy is not None:
        _, above = busy_below_above(busy)
        covered = interior & above
        has_cov = covered.any(axis=2)
        top = np.where(has_cov, highest_layer(covered), top)
    cells = np.argwhere(has)
    return cells, top[has]


def wall_stacks(busy: np.ndarray, interior: np.ndarray, voxel_size: float,
                min_height: float) -> np.ndarray:
    """Stacks that are solid from their lowest busy voxel up to at least ``min_height``.

    The interior of Eq. (1) can continue above a wall: where a room's ceiling is higher than its
    neighbour's, the free voxels over the lower room's ceiling, in the stacks of its wall faces
    and of the wall itself, are enclosed too (busy below, the higher room's walls around).
    Such a stack holds interior voxels, but no floor: nobody stands on a wall. Taken as a cell
    of the 2D map (§3.2), it joins the rooms on either side of the wall, the growth of §3.3
    runs along it, and a small room meets its neighbours along its walls as if they were open
    (docs/evaluation.md, "Buildings never tuned on").

    Parameters
    ----------
    busy, interior : (nx, ny, nz) bool ndarray
    voxel_size : float [m]
    min_height : float [m]
        Least height of the solid run from the stack's lowest busy voxel to its lowest interior
        voxel (a door, 2.0-2.1 m high, has free voxels from the floor up; a wall has none); 0
        marks no stack.

    Returns
    -------
    (nx, ny) bool ndarray
        True for the wall stacks that hold interior voxels above the wall.
    """
    nz = busy.shape[2]
    has_interior = interior.any(axis=2)
    if min_height <= 0 or not has_interior.any():
        return np.zeros(busy.shape[:2], dtype=bool)
    lowest_busy = lowest_layer(busy)
    lowest_interior = lowest_layer(interior)
    # the solid run starts at the lowest busy voxel and ends at the first voxel that is not
    # busy; the stack is a wall when that voxel is its lowest interior one
    gap = ~busy & (np.arange(nz) >= lowest_busy[..., None])
    run_end = np.argmax(gap, axis=2)
    solid = has_interior & (lowest_busy < lowest_interior) & (run_end == lowest_interior)
    return solid & ((run_end - lowest_busy) * voxel_size >= min_height - 1e-9)


def superpixels(cells: np.ndarray, block: int) -> np.ndarray:
    """Cut 2D cells into connected pieces that each fit in a ``block`` x ``block`` square.

    Parameters
    ----------
    cells : (C, 2) int ndarray
        Cell indices (i, j), unique.
    block : int
        Square side in cells.

    Returns
    -------
    (C,) int64 ndarray
        Superpixel id per cell, 0..S-1. Cells of one superpixel are 4-connected inside one
        block, so a piece never straddles a wall.
    """
    if len(cells) == 0:
        return np.zeros(0, dtype=np.int64)
    a, b = neighbour_pairs(cells, ((1, 0), (0, 1)))
    blk = cells // block
    same = (blk[a] == blk[b]).all(axis=1)
    graph = symmetric_graph(len(cells), a[same], b[same], np.ones(int(same.sum())))
    _, labels = csgraph.connected_components(graph, directed=False)
    return labels.astype(np.int64)


def farthest_point_targets(xy: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    """Indices of ``count`` points of ``xy`` spread evenly by farthest-point sampling.

    Parameters
    ----------
    xy : (S, 2) float ndarray [m]
    count : int
    rng : numpy.random.Generator

    Returns
    -------
    (min(count, S),) int64 ndarray
    """
    n = len(xy)
    count = min(count, n)
    chosen = np.empty(count, dtype=np.int64)
    chosen[0] = rng.integers(n)
    dist = np.linalg.norm(xy - xy[chosen[0]], axis=1)
    for k in range(1, count):
        chosen[k] = int(np.argmax(dist))
        np.minimum(dist, np.linalg.norm(xy - xy[chosen[k]], axis=1), out=dist)
    return chosen


def visibility_vectors(busy: np.ndarray, voxel_size: float,
                       sources: np.ndarray, targets: np.ndarray, max_range: float,
                       chunk_samples: int = 4_000_000) -> np.ndarray:
    """V_i(p) of Eq. (3): whether target i is visible from source p.

    A target is visible when no busy voxel lies on the 3D segment between the two voxel
    centres (§3.2), sampled every half voxel, and it is within ``max_range``.

    Parameters
    ----------
    busy : (nx, ny, nz) bool ndarray
    voxel_size : float [m]
    sources : (S, 3) int ndarray
        Voxel indices of the sources.
    targets : (T, 3) int ndarray
        Voxel indices of the targets.
    max_range : float [m]

    Returns
    -------
    (S, T) bool ndarray
    """
    src = np.asarray(sources, dtype=np.float64)
    tgt = np.asarray(targets, dtype=np.float64)
    vis = np.zeros((len(src), len(tgt)), dtype=bool)
    # pairs in range
    d = np.linalg.norm(src[:, None, :2] - tgt[None, :, :2], axis=2)
    pi, ti = np.nonzero(d <= max_range / voxel_size)
    if len(pi):
        vis[pi, ti] = segments_clear(busy, src[pi], tgt[ti], chunk_samples)
    return vis


def segments_clear(busy: np.ndarray, starts: np.ndarray, ends: np.ndarray,
                   chunk_samples: int = 4_000_000) -> np.ndarray:
    """Whether the 3D segment between each pair of voxel centres crosses no busy voxel.

    Each segment is sampled every half voxel, its end points excluded (§3.2).

    Parameters
    ----------
    busy : (nx, ny, nz) bool ndarray
    starts, ends : (M, 3) int or float ndarray
        Voxel indices of the end points.
    chunk_samples : int
        Samples processed at a time (bounds the memory).

    Returns
    -------
    (M,) bool ndarray
    """
    shape = np.asarray(busy.shape)
    flat = busy.ravel()
    src = np.asarray(starts, dtype=np.float64) + 0.5
    seg = np.asarray(ends, dtype=np.float64) + 0.5 - src
    clear = np.ones(len(src), dtype=bool)
    if len(src) == 0:
        return clear
    n_samples = np.maximum(np.ceil(np.linalg.norm(seg, axis=1) * 2.0).astype(np.int64) - 1, 0)
    order = np.argsort(n_samples, kind='stable')
    src32 = src[order].astype(np.float32)
    seg32 = seg[order].astype(np.float32)
    n_samples = n_samples[order]
    index_dtype = np.int32 if busy.size < 2**31 else np.int64
    out = np.ones(len(src), dtype=bool)
    start = 0
    while start < len(src):
        # pairs are sorted by length: the chunk's last pair is its longest
        cost = np.arange(1, len(src) - start + 1) * np.maximum(n_samples[start:], 1)
        stop = start + max(1, int(np.searchsorted(cost, chunk_samples, side='right')))
        sl = slice(start, stop)
        m = max(int(n_samples[stop - 1]), 1)
        n = n_samples[sl, None].astype(np.float32)
        # samples past a pair's own count repeat its last sample, so no validity mask is needed
        t = np.minimum(np.arange(1, m + 1, dtype=np.float32)[None, :], n) / (n + 1.0)
        lin = np.zeros(t.shape, dtype=index_dtype)
        for axis in range(3):
            coord = src32[sl, axis, None] + t * seg32[sl, axis, None]
            idx = np.clip(coord.astype(index_dtype), 0, shape[axis] - 1)
            lin = lin * shape[axis] + idx if axis else idx
        out[sl] = ~flat[lin].any(axis=1)
        start = stop
    clear[order] = out
    return clear


def visibility_distance(va: np.ndarray, vb: np.ndarray) -> np.ndarray:
    """D_vis of Eq. (3): normalised Hamming distance of visibility vectors.

    ``D_vis(p, q) = hamming(V(p), V(q)) / (sum_i V_i(p) + sum_i V_i(q))``, 0 when neither
    sees anything.

    Parameters
    ----------
    va, vb : (M, T) bool ndarray
        Visibility vectors of M pairs (p, q).

    Returns
    -------
    (M,) float64 ndarray in [0, 1]
    """
    ham = np.count_nonzero(va != vb, axis=1).astype(np.float64)
    tot = va.sum(axis=1) + vb.sum(axis=1)
    return np.divide(ham, tot, out=np.zeros_like(ham), where=tot > 0)
