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


def make_grid(points: np.ndarray, voxel_size: float, max_voxels: int) -> VoxelGrid:
    """The voxel grid spanning the bounding box of ``points`` (§3.1).

    Parameters
    ----------
    points : (N, 3) float ndarray [m]
        Finite points.
    voxel_size : float [m]
    max_voxels : int
        Refuse grids larger than this (a stray point kilometres away would otherwise
        allocate an enormous grid).
    """
    lo = points.min(axis=0)
    hi = points.max(axis=0)
    shape = tuple(int(v) for v in np.floor((hi - lo) / voxel_size).astype(np.int64) + 1)
    n_voxels = int(np.prod(np.asarray(shape, dtype=np.int64)))
    if n_voxels > max_voxels:
        extent = ' x '.join(f'{v:.1f}' for v in hi - lo)
        raise SegmentationError(
            f'the cloud spans {extent} m, which needs {n_voxels} voxels of {voxel_size} m '
            f'(more than max_voxels={max_voxels}); remove outliers or raise voxel_size')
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
