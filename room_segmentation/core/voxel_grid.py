"""§3.1 Voxelization of the bounding box: busy voxels and the point-to-voxel map."""

from __future__ import annotations

import numpy as np

from .result import SegmentationError, VoxelGrid


def finite_points(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Keep the finite rows of ``points``.

    Parameters
    ----------
    points : (N, 3) array_like [m]

    Returns
    -------
    finite : (M, 3) float64 ndarray [m]
        Rows of ``points`` with three finite coordinates.
    keep : (N,) bool ndarray
        Which input rows were kept.
    """
    pts = np.asarray(points)
    if pts.ndim != 2 or pts.shape[1] < 3:
        raise SegmentationError(f'points must be an (N, 3) array, got shape {pts.shape}')
    if not np.issubdtype(pts.dtype, np.number):
        raise SegmentationError(f'points must be numeric, got dtype {pts.dtype}')
    pts = pts[:, :3].astype(np.float64, copy=False)
    keep = np.isfinite(pts).all(axis=1)
    return pts[keep], keep


def main_body(points: np.ndarray, gap: float, min_fraction: float) -> np.ndarray:
    """Which points belong to the cloud's main body, and not to stray far-away clusters.

    A laser scan holds a few points far from the building (reflections, a tree through a
    window, a passer-by's mixed pixels); kept, they stretch the bounding box of §3.1 until the
    voxel grid no longer fits in memory.  The points are binned into cubes of edge ``gap``;
    cubes that touch (26-neighbourhood) form clusters, so clusters are separated by at least
    ``gap`` of empty space.  Clusters holding fewer than ``min_fraction`` of the points are
    outliers.

    Parameters
    ----------
    points : (N, 3) float ndarray [m]
        Finite points.
    gap : float [m]
        Cube edge; 0 keeps every point.
    min_fraction : float
        Smallest share of the points a kept cluster holds, in [0, 1).

    Returns
    -------
    (N,) bool ndarray
        True for points of the main body (always at least the largest cluster); all True
        when the kept clusters would hold less than half of the points (a cloud sparse all
        over for this ``gap``, or one in millimetres, has no main body to protect).
    """
    from scipy.sparse import coo_array
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    n = len(points)
    if gap <= 0 or n == 0:
        return np.ones(n, dtype=bool)
    cube = np.floor((points - points.min(axis=0)) / gap).astype(np.int64)
    cubes, cube_of, counts = _bin_cubes(cube)
    if len(cubes) == 1:
        return np.ones(n, dtype=bool)
    pairs = cKDTree(cubes).query_pairs(np.sqrt(3.0) + 1e-6, output_type='ndarray')
    m = len(cubes)
    graph = coo_array((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(m, m))
    _, component = connected_components(graph, directed=False)
    size = np.bincount(component, weights=counts)
    keep_component = (size >= min_fraction * n) | (size == size.max())
    if size[keep_component].sum() < 0.5 * n:      # no main body: sparse all over (or in mm)
        return np.ones(n, dtype=bool)
    return keep_component[component[cube_of]]


def _bin_cubes(cube: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distinct rows of ``cube`` ((N, 3) int64, >= 0), each row's index into them, counts."""
    dims = cube.max(axis=0) + 1
    if float(np.prod(dims.astype(np.float64))) >= 2.0 ** 62:      # absurd extents only
        cubes, cube_of, counts = np.unique(cube, axis=0, return_inverse=True,
                                           return_counts=True)
        return cubes, cube_of.ravel(), counts
    key = (cube[:, 0] * dims[1] + cube[:, 1]) * dims[2] + cube[:, 2]
    if int(np.prod(dims)) <= 50_000_000:                         # a dense count is linear
        counts = np.bincount(key, minlength=int(np.prod(dims)))
        present = np.flatnonzero(counts)
        rank = np.zeros(len(counts), dtype=np.int64)
        rank[present] = np.arange(len(present))
        keys, cube_of, counts = present, rank[key], counts[present]
    else:
        keys, cube_of, counts = np.unique(key, return_inverse=True, return_counts=True)
    cubes = np.column_stack(np.unravel_index(keys, tuple(int(d) for d in dims)))
    return cubes.astype(np.int64), cube_of.ravel(), counts


def make_grid(points: np.ndarray, voxel_size: float, max_voxels: int) -> VoxelGrid:
    """The voxel grid spanning the bounding box of ``points`` (§3.1).

    The grid's corner is the largest multiple of ``voxel_size`` at or below the points' minimum
    along each axis.

    Parameters
    ----------
    points : (N, 3) float ndarray [m]
        Finite points.
    voxel_size : float [m]
    max_voxels : int
        Refuse grids larger than this (a stray point kilometres away would otherwise
        allocate an enormous grid).
    """
    # anchored at multiples of voxel_size, so dropping or adding far points never shifts
    # the voxels of the rest of the cloud (a sub-voxel shift changes the busy pattern)
    lo = np.minimum(np.floor(points.min(axis=0) / voxel_size) * voxel_size, points.min(axis=0))
    hi = points.max(axis=0)
    shape = tuple(int(v) for v in np.floor((hi - lo) / voxel_size).astype(np.int64) + 1)
    n_voxels = int(np.prod(np.asarray(shape, dtype=np.int64)))
    if n_voxels > max_voxels:
        extent = ' x '.join(f'{v:.1f}' for v in hi - lo)
        hint = ('; coordinates in millimetres? convert them to metres'
                if float(np.max(hi - lo)) > 2000.0 else '')
        raise SegmentationError(
            f'the cloud spans {extent} m, which needs {n_voxels} voxels of {voxel_size} m '
            f'(more than max_voxels={max_voxels}); remove outliers or raise voxel_size{hint}')
    return VoxelGrid(origin=lo.copy(), voxel_size=float(voxel_size), shape=shape)


def voxel_indices(grid: VoxelGrid, points: np.ndarray) -> np.ndarray:
    """Linear (C-order) voxel index of each point.

    Parameters
    ----------
    grid : VoxelGrid
    points : (N, 3) float ndarray [m]
        Points inside the grid's bounding box.

    Returns
    -------
    (N,) int64 ndarray
        ``np.ravel_multi_index`` of each point's voxel.
    """
    ijk = np.floor((points - grid.origin) / grid.voxel_size).astype(np.int64)
    np.clip(ijk, 0, np.asarray(grid.shape) - 1, out=ijk)
    nx, ny, nz = grid.shape
    return (ijk[:, 0] * ny + ijk[:, 1]) * nz + ijk[:, 2]


def occupancy(grid: VoxelGrid, point_voxel: np.ndarray) -> np.ndarray:
    """Busy voxels: those holding at least one point (§3.1).

    Parameters
    ----------
    grid : VoxelGrid
    point_voxel : (N,) int64 ndarray
        Linear voxel index per point, from :func:`voxel_indices`.

    Returns
    -------
    busy : (nx, ny, nz) bool ndarray
    """
    n = int(np.prod(grid.shape))
    busy = np.zeros(n, dtype=bool)
    busy[point_voxel] = True
    return busy.reshape(grid.shape)
