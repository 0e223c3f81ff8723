"""§3.1 Dominant directions: a Mixture-of-Manhattan-Frames style clustering of normals.

The paper estimates the main directions with the Mixture of Manhattan Frames (MMF, ref. [13]),
"essentially a formulation of K-means clustering on a hypersphere" that may find more than
three directions. We cluster surface normals as *axes* (n and -n are the same direction) with
spherical k-means, and take the two largest near-horizontal axes as dom1 and dom2. Nothing
assumes the axes are orthogonal or aligned with x/y.
"""

from __future__ import annotations

import numpy as np


def estimate_normals(points: np.ndarray, radius: float, max_nn: int,
                     max_samples: int, rng: np.random.Generator) -> np.ndarray:
    """Unit surface normals of a subsample of ``points``.

    Parameters
    ----------
    points : (N, 3) float ndarray [m]
    radius : float [m]
        Neighbourhood radius of the local plane fit (open3d hybrid search).
    max_nn : int
        Most neighbours per fit.
    max_samples : int
        Normals returned at most (random subset).
    rng : numpy.random.Generator

    Returns
    -------
    (M, 3) float64 ndarray
        Unit normals (sign arbitrary), M <= max_samples.
    """
    import open3d as o3d

    # Thin the cloud first: the normals only need to represent surface area evenly.
    if len(points) > 4 * max_samples:
        points = points[rng.choice(len(points), 4 * max_samples, replace=False)]
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    cloud = cloud.voxel_down_sample(radius / 4.0)
    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=radius, max_nn=max_nn))
    normals = np.asarray(cloud.normals)
    normals = normals[np.isfinite(normals).all(axis=1)]
    norms = np.linalg.norm(normals, axis=1)
    normals = normals[norms > 0.5] / norms[norms > 0.5, None]
    if len(normals) > max_samples:
        normals = normals[rng.choice(len(normals), max_samples, replace=False)]
    return normals


def _dots(vectors: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """``vectors @ axes.T`` for (M, 3) x (K, 3), as three fused multiply-adds.

    A tall-skinny BLAS call is slow with some OpenBLAS core types; this is not.
    """
    return (vectors[:, 0:1] * axes[:, 0] + vectors[:, 1:2] * axes[:, 1]
            + vectors[:, 2:3] * axes[:, 2])


def spherical_axis_kmeans(normals: np.ndarray, k: int, rng: np.random.Generator,
                          iterations: int = 30) -> tuple[np.ndarray, np.ndarray]:
    """K-means on the sphere with antipodal symmetry (axes, not vectors).

    Assignment maximises ``|n . c|``; each centre is the principal eigenvector of the scatter
    matrix of its members, so a cluster's axis is the mean direction on the projective sphere.

    Parameters
    ----------
    normals : (M, 3) float ndarray
        Unit vectors.
    k : int
        Number of axes.
    rng : numpy.random.Generator

    Returns
    -------
    axes : (k', 3) float64 ndarray
        Unit axes (k' <= k, empty clusters dropped), sorted by decreasing membership.
    counts : (k',) int64 ndarray
        Number of normals assigned to each axis.
    """
    k = min(k, len(normals))
    # k-means++ seeding with the axis dissimilarity 1 - |cos|
    centres = [normals[rng.integers(len(normals))]]
    for _ in range(1, k):
        sim = np.abs(_dots(normals, np.asarray(centres))).max(axis=1)
        weight = np.clip(1.0 - sim, 0.0, None) ** 2
        if weight.sum() <= 0:
            break
        centres.append(normals[rng.choice(len(normals), p=weight / weight.sum())])
    centres = np.asarray(centres)
    k = len(centres)
    assign = np.zeros(len(normals), dtype=np.int64)
    # the six distinct entries of n n^T, summed per cluster with bincount
    rows, cols = np.triu_indices(3)
    outer = normals[:, rows] * normals[:, cols]
    for it in range(iterations):
        new_assign = np.abs(_dots(normals, centres)).argmax(axis=1)
        if it > 0 and np.array_equal(new_assign, assign):
            break
        assign = new_assign
        sums = np.stack([np.bincount(assign, weights=outer[:, e], minlength=k)
                         for e in range(len(rows))], axis=1)
        scatter = np.zeros((k, 3, 3))
        scatter[:, rows, cols] = sums
        scatter[:, cols, rows] = sums
        counts = np.bincount(assign, minlength=k)
        _, vecs = np.linalg.eigh(scatter)
        centres = np.where(counts[:, None] > 0, vecs[:, :, -1], centres)
    counts = np.bincount(assign, minlength=len(centres))
    order = np.argsort(-counts, kind='stable')
    order = order[counts[order] > 0]
    return centres[order], counts[order]


def _horizontal(axis: np.ndarray) -> np.ndarray:
    h = np.array([axis[0], axis[1], 0.0])
    return h / np.linalg.norm(h)


def dominant_directions(axes: np.ndarray, counts: np.ndarray, max_tilt_deg: float,
                        min_separation_deg: float) -> np.ndarray:
    """Pick dom1 and dom2, the two most supported horizontal directions (§3.1).

    Parameters
    ----------
    axes : (K, 3) float ndarray
        Unit axes sorted by decreasing support, from :func:`spherical_axis_kmeans`.
    counts : (K,) int ndarray
        Support of each axis.
    max_tilt_deg : float [deg]
        An axis within this angle of the horizontal plane is a wall normal.
    min_separation_deg : float [deg]
        dom2 must make at least this angle with dom1 (modulo 180 deg).

    Returns
    -------
    (2, 3) float64 ndarray
        Horizontal unit vectors dom1 and dom2. If no second wall direction exists, dom2 is dom1
        turned by 90 deg; with no wall direction at all, x and y.
    """
    sin_tilt = np.sin(np.radians(max_tilt_deg))
    horizontal = [a for a in axes if abs(a[2]) <= sin_tilt]
    if not horizontal:
        return np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    dom1 = _horizontal(horizontal[0])
    cos_sep = np.cos(np.radians(min_separation_deg))
    for a in horizontal[1:]:
        cand = _horizontal(a)
        if abs(cand @ dom1) <= cos_sep:
            return np.array([dom1, cand])
    return np.array([dom1, [-dom1[1], dom1[0], 0.0]])


def estimate_dominant_directions(points: np.ndarray, params, rng: np.random.Generator
                                 ) -> np.ndarray:
    """dom1 and dom2 of a cloud: normals, spherical k-means, horizontal selection (§3.1).

    Parameters
    ----------
    points : (N, 3) float ndarray [m]
    params : SegmentationParams
    rng : numpy.random.Generator

    Returns
    -------
    (2, 3) float64 ndarray
        Horizontal unit vectors dom1 and dom2.
    """
    normals = estimate_normals(points, params.normal_radius, params.normal_max_nn,
                               params.direction_max_samples, rng)
    if len(normals) < params.direction_clusters:
        return np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    axes, counts = spherical_axis_kmeans(normals, params.direction_clusters, rng)
    return dominant_directions(axes, counts, params.horizontal_max_tilt_deg,
                               params.direction_min_separation_deg)
