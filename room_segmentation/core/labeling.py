"""§3.4 Mapping the labelled free space back to busy voxels and to the input points."""

from __future__ import annotations

import numpy as np
from scipy import ndimage
from scipy.sparse import csgraph
from scipy.spatial import cKDTree

from .cells import neighbour_pairs, symmetric_graph
from .free_space import highest_layer, lowest_layer


def label_stacks(room_map: np.ndarray, interior: np.ndarray) -> np.ndarray:
    """Propagate each cell's label down its stack onto the interior free voxels (§3.4).

    Parameters
    ----------
    room_map : (nx, ny) int ndarray
        Room id per cell, -1 for none.
    interior : (nx, ny, nz) bool ndarray

    Returns
    -------
    (nx, ny, nz) int32 ndarray
        Room id of each interior free voxel, -1 elsewhere.
    """
    labels = np.broadcast_to(room_map[:, :, None], interior.shape)
    return np.where(interior, labels, -1).astype(np.int32)


def roofed_columns(busy: np.ndarray, voxel_size: float, min_headroom: float,
                   neighbourhood: float = 0.0) -> np.ndarray:
    """Columns with a roof: free voxels between the lowest and highest busy voxel.

    A floor under a ceiling, a table or a lintel is roofed; a wall (busy all the way up) and
    the ground outside (nothing above it) are not. Far from every tripod a scan samples the
    floor and the ceiling a few points per square metre, so most stacks there hold a floor
    hit or a ceiling hit, not both. With ``neighbourhood`` > 0 the lowest and the highest
    busy voxel are taken over the stacks within that distance (a square window), and the
    stack's own busy voxels are what is not free between them: a wall stays unroofed, and
    the ground outside is roofed only right beside a wall.

    Parameters
    ----------
    busy : (nx, ny, nz) bool ndarray
    voxel_size : float [m]
    min_headroom : float [m]
        Least total height of the free voxels between the lowest and highest busy voxel.
    neighbourhood : float [m]
        Half-width of the window of stacks whose floor and roof count; 0 = the stack's own.

    Returns
    -------
    (nx, ny) bool ndarray
    """
    nz = busy.shape[2]
    count = busy.sum(axis=2)
    low = lowest_layer(busy)                                  # empty stacks: no floor ...
    high = np.where(count > 0, highest_layer(busy), -1)       # ... and no roof
    steps = int(round(neighbourhood / voxel_size))
    if steps > 0:
        size = 2 * steps + 1
        low = ndimage.minimum_filter(low, size=size, mode='constant', cval=nz)
        high = ndimage.maximum_filter(high, size=size, mode='constant', cval=-1)
    free_between = high - low + 1 - count
    # high > low: two busy layers (in one stack, at least two busy voxels)
    return (high > low) & (free_between * voxel_size >= min_headroom - 1e-9)


def extend_under_roof(room_map: np.ndarray, roofed: np.ndarray, voxel_size: float,
                      reach: float) -> np.ndarray:
    """Spread each room's label over the roofed columns next to it, nearest room first.

    The interior of §3.1 stops short of floor that the scan saw only from far or at a grazing
    angle (furniture shadows, the corners of cluttered rooms, niches). Such a column still
    lies under the room's ceiling, and walls are not roofed, so a path through roofed columns
    does not leave the room except through a door. Each unlabelled roofed column reached from
    a room's cells within ``reach`` along such a path (8-connected, geodesic) takes the label
    of the nearest room. Labelled columns are never changed.

    Parameters
    ----------
    room_map : (nx, ny) int ndarray
        Room id per cell, -1 for none.
    roofed : (nx, ny) bool ndarray
        From :func:`roofed_columns`.
    voxel_size : float [m]
    reach : float [m]
        Longest path from a room's cells; 0 = no spreading.

    Returns
    -------
    (nx, ny) int32 ndarray
        ``room_map`` with the reached columns filled in.
    """
    out = np.asarray(room_map, dtype=np.int32).copy()
    labelled = out >= 0
    open_cells = roofed & ~labelled
    if reach <= 0 or not open_cells.any() or not labelled.any():
        return out
    steps = max(1, int(np.ceil(reach / voxel_size)))
    near = ndimage.binary_dilation(labelled, np.ones((3, 3), bool), iterations=steps)
    open_cells &= near
    sources = labelled & ndimage.binary_dilation(open_cells, np.ones((3, 3), bool))
    if not sources.any():
        return out                                # no roofed column touches a room
    cells = np.argwhere(open_cells | sources)
    is_source = sources[cells[:, 0], cells[:, 1]]
    a, b = neighbour_pairs(cells)
    keep = ~(is_source[a] & is_source[b])
    a, b = a[keep], b[keep]
    if len(a) == 0:
        return out
    length = np.hypot(*(cells[a] - cells[b]).T.astype(np.float64)) * voxel_size
    graph = symmetric_graph(len(cells), a, b, length)
    dist, _, nearest = csgraph.dijkstra(graph, indices=np.nonzero(is_source)[0],
                                        min_only=True, limit=reach + 1e-9,
                                        return_predecessors=True)
    won = ~is_source & (nearest >= 0) & np.isfinite(dist)
    src = cells[nearest[won]]
    dst = cells[won]
    out[dst[:, 0], dst[:, 1]] = out[src[:, 0], src[:, 1]]
    return out


def label_busy_voxels(voxel_labels: np.ndarray, busy: np.ndarray, voxel_size: float,
                      k: int, max_distance: float) -> np.ndarray:
    """Give every busy voxel the majority label of its k nearest labelled free voxels (§3.4).

    Parameters
    ----------
    voxel_labels : (nx, ny, nz) int ndarray
        Labels of the free voxels (-1 unlabelled).
    busy : (nx, ny, nz) bool ndarray
        Busy voxels to label (in practice only those holding points are needed).
    voxel_size : float [m]
    k : int
        Neighbours voted (paper: 10).
    max_distance : float [m]
        A busy voxel whose nearest labelled free voxel is farther stays -1 (clutter outside
        the building, the facade's far side).

    Returns
    -------
    (nx, ny, nz) int32 ndarray
        ``voxel_labels`` with the busy voxels filled in.
    """
    out = voxel_labels.astype(np.int32, copy=True)
    free_idx = np.argwhere(voxel_labels >= 0)
    busy_idx = np.argwhere(busy)
    if len(free_idx) == 0 or len(busy_idx) == 0:
        return out
    k = min(k, len(free_idx))
    tree = cKDTree(free_idx.astype(np.float32))
    dist, nn = tree.query(busy_idx.astype(np.float32), k=k,
                          distance_upper_bound=max_distance / voxel_size + 1e-6)
    if k == 1:
        dist, nn = dist[:, None], nn[:, None]
    found = np.isfinite(dist)
    neighbour_labels = np.full(nn.shape, -1, dtype=np.int64)
    neighbour_labels[found] = voxel_labels[tuple(free_idx[nn[found]].T)]
    out[tuple(busy_idx.T)] = _majority(neighbour_labels)
    return out


def _majority(labels: np.ndarray) -> np.ndarray:
    """Most frequent label >= 0 of each row of ``labels`` (ties: smallest id); -1 if none.

    Parameters
    ----------
    labels : (M, k) int ndarray

    Returns
    -------
    (M,) int32 ndarray
    """
    m = len(labels)
    out = np.full(m, -1, dtype=np.int32)
    if m == 0:
        return out
    valid = labels >= 0
    if not valid.any():
        return out
    n_lab = int(labels.max()) + 1
    rows = np.repeat(np.arange(m), labels.shape[1])[valid.ravel()]
    votes = np.zeros((m, n_lab), dtype=np.int32) if m * n_lab <= 50_000_000 else None
    if votes is not None:
        np.add.at(votes, (rows, labels.ravel()[valid.ravel()]), 1)
        best = votes.argmax(axis=1)
        has = valid.any(axis=1)
        out[has] = best[has]
        return out
    # large label sets: sort-based vote
    key = rows.astype(np.int64) * n_lab + labels.ravel()[valid.ravel()]
    uniq, counts = np.unique(key, return_counts=True)
    r = uniq // n_lab
    order = np.lexsort((uniq % n_lab, -counts, r))
    r_sorted = r[order]
    first = np.ones(len(order), dtype=bool)
    first[1:] = r_sorted[1:] != r_sorted[:-1]
    out[r_sorted[first]] = (uniq[order][first] % n_lab).astype(np.int32)
    return out


def label_points(voxel_labels: np.ndarray, point_voxel: np.ndarray) -> np.ndarray:
    """Each input point takes its voxel's label (§3.4).

    Parameters
    ----------
    voxel_labels : (nx, ny, nz) int ndarray
    point_voxel : (N,) int64 ndarray
        Linear voxel index per point.

    Returns
    -------
    (N,) int32 ndarray
    """
    return voxel_labels.ravel()[point_voxel].astype(np.int32)
