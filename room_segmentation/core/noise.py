"""Uniform noise left out of the occupancy grid of §3.1 (our extension; not in the paper).

§3.1 calls a free voxel interior when busy voxels lie below, above and along the dominant
directions around it. Points scattered through the bounding box (mixed pixels, dust, a faulty
range sensor: "uniform noise") put busy voxels in mid-air, and rays from every free voxel then
meet busy voxels: pockets of the outside become interior and segments of their own, and the
noise voxels inside the building cut rooms. With 5 % of uniform random points a six-room
building came out in 18 and 33 segments (docs/evaluation.md, "Robustness").

A noise point falls alone into its voxel, with at most one other busy voxel among the 26 around
it: a *lone voxel*. A sampled surface makes few of them: the 68 benchmark scans, dense and clean,
have 0.0-1.0 % of their busy voxels lone. The thinned scans have more (one point in twenty: 5-11
%), because their surfaces hold one or two points per voxel, which the share of lone voxels
alone cannot tell from noise. So the cloud is taken for noisy when

* at least ``lone_share`` of its busy voxels are lone, and
* its busy voxels hold at least ``min_density`` points on average (the surfaces are sampled
  densely enough that a lone voxel is not a sparse stretch of surface).

Then every busy voxel holding at most ``SPARSE_MAX_POINTS`` points whose 26 neighbours hold
fewer than ``SPARSE_NEIGHBOUR_FACTOR`` times that average is left out of the occupancy: a voxel
of a densely sampled surface has several densely filled neighbours, a noise voxel in mid-air
has none. Clouds that are not noisy keep their occupancy exactly, so the filter changes nothing
on the benchmark's scans.
"""

from __future__ import annotations

import numpy as np

SPARSE_MAX_POINTS = 2
"""A busy voxel with more points than this is never left out as noise."""
SPARSE_NEIGHBOUR_FACTOR = 2.0
"""A sparse voxel is noise when its 26 neighbours hold fewer than this many times the mean
number of points per busy voxel."""


def _box_sum(a: np.ndarray, dtype) -> np.ndarray:
    """Sum of ``a`` over the 3 x 3 x 3 block around each voxel (zero outside the grid).

    Three passes of a 3-tap sum along each axis, in ``dtype`` (which must hold 27 * a.max()).

    Parameters
    ----------
    a : (nx, ny, nz) ndarray

    Returns
    -------
    (nx, ny, nz) ndarray of ``dtype``
    """
    out = a.astype(dtype)
    for axis in range(3):
        pad = [(0, 0)] * 3
        pad[axis] = (1, 1)
        p = np.pad(out, pad)
        n = out.shape[axis]
        take = [slice(None)] * 3
        acc = None
        for k in range(3):
            take[axis] = slice(k, k + n)
            acc = p[tuple(take)].copy() if acc is None else acc + p[tuple(take)]
        out = acc
    return out


def voxel_counts(shape: tuple[int, int, int], point_voxel: np.ndarray) -> np.ndarray:
    """Points per voxel, clipped to 255.

    Parameters
    ----------
    shape : tuple of 3 int
        Grid shape (nx, ny, nz).
    point_voxel : (N,) int64 ndarray
        Linear (C-order) voxel index per point.

    Returns
    -------
    (nx, ny, nz) uint8 ndarray
    """
    counts = np.bincount(point_voxel, minlength=int(np.prod(shape)))
    return np.minimum(counts, 255).astype(np.uint8).reshape(shape)


def noise_statistics(counts: np.ndarray, n_points: int) -> tuple[float, float]:
    """Share of lone busy voxels and mean points per busy voxel of a grid (module docstring).

    Parameters
    ----------
    counts : (nx, ny, nz) uint8 ndarray
        Points per voxel (:func:`voxel_counts`).
    n_points : int
        Points in the grid (the counts are clipped, the mean is not).

    Returns
    -------
    lone_share : float
        Share of the busy voxels that hold one point and have at most one busy voxel among the
        26 around them.
    mean_points : float
        Mean points per busy voxel.
    """
    busy = counts > 0
    n_busy = int(np.count_nonzero(busy))
    if n_busy == 0:
        return 0.0, 0.0
    neighbours = _box_sum(busy, np.uint8)       # includes the voxel itself
    lone = (counts == 1) & (neighbours <= 2)
    return float(np.count_nonzero(lone)) / n_busy, n_points / n_busy


def noise_voxels(counts: np.ndarray, n_points: int, lone_share: float,
                 min_density: float) -> np.ndarray:
    """Busy voxels taken for uniform noise; none unless the cloud is noisy (module docstring).

    Parameters
    ----------
    counts : (nx, ny, nz) uint8 ndarray
        Points per voxel (:func:`voxel_counts`).
    n_points : int
        Points in the grid.
    lone_share : float
        Least share of lone busy voxels of a noisy cloud, in (0, 1].
    min_density : float [points per busy voxel]
        Least mean number of points per busy voxel of a noisy cloud.

    Returns
    -------
    (nx, ny, nz) bool ndarray
        True for the busy voxels to leave out of the occupancy.
    """
    share, mean_points = noise_statistics(counts, n_points)
    if share < lone_share or mean_points < min_density:
        return np.zeros(counts.shape, dtype=bool)
    around = _box_sum(counts, np.uint16) - counts
    return ((counts > 0) & (counts <= SPARSE_MAX_POINTS)
            & (around < SPARSE_NEIGHBOUR_FACTOR * mean_points))
