"""§3.4 Mapping the labelled free space back to busy voxels and to the input points."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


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
