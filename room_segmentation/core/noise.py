"""Uniform noise left out of the occupancy grid of §3.1 (our extension; not in the paper).

§3.1 calls a free voxel interior when busy voxels lie below, above and along the dominant
directions around it. Points scattered through the bounding box (mixed pixels, dust, a faulty
range sensor: "uniform noise") put busy voxels in mid-air, and rays from every free voxel then
meet busy voxels: pockets of the outside become interior and segments of their own, and the
noise voxels inside the building cut rooms. With 5 % of uniform random points a six-room
building came out in 18 and 33 segments (docs/evaluation.md, "Robustness").

A noise point falls alone into its cell, with at most one other busy cell among the 26 around
it: a *lone cell*. A sampled surface makes few of them: the 68 benchmark scans, dense and clean,
have 0.0-1.0 % of their busy voxels lone. The thinned scans have more (one point in twenty: 5-11
%), because their surfaces hold one or two points per voxel, which the share of lone cells
alone cannot tell from noise. So a cloud is taken for noisy, on a grid of cubic cells, when

* at least ``lone_share`` of its busy cells are lone, and
* its busy cells hold at least ``min_density`` points on average (the surfaces are sampled
  densely enough that a lone cell is not a sparse stretch of surface).

Then every busy cell holding at most ``SPARSE_MAX_POINTS`` points whose 26 neighbours hold fewer
than ``SPARSE_NEIGHBOUR_FACTOR * min_density`` points is noise: a cell of a surface continues in
at least two busy neighbours along it, which in a cloud this dense hold about ``min_density``
points each or more, while a noise cell in mid-air has none. (A first version asked for fewer
than twice the cloud's own mean instead: in the extruded ROSE2 maps, whose walls are sparse in
a cloud of 11-14 points per busy voxel, that took the walls with the noise and lost 8-24 points
of IoU at 0.5-2 % of noise. Asking for only one busy neighbour at most kept those walls but left
most of the noise of the dense scans.) On voxels the two are combined where the noise is sparse:
when the sparse cells in mid-air are so few that a noise voxel expects fewer than
``SPARSE_NOISE_MAX_NEIGHBOURS`` (one) of them among its 26 neighbours (26 times their share of
the grid's cells, an upper bound of the noise's, since sparse stretches of surface count too),
a noise voxel seldom touches another (two or more: under 26 %), while a sparse stretch of wall
continues in at least two busy neighbours along it. Then only the sparse cells with at most one
busy neighbour go. Denser noise touches itself, and all the sparse cells in mid-air go; on the
finer cells (below) the surfaces are dense, so the rule is not needed there.

The cells are the voxels first. When the noise is dense enough that its voxels touch (about one
noise point per three voxels: 1 % of the points of a 28.8 M-point scan), few of them are lone;
a cloud that is not noisy at the voxel size, but whose voxels are often sparse (at least
``FINER_MIN_SPARSE_SHARE`` of them hold a point or two), is looked at again on cells of half the
voxel size, where the noise is eight times sparser and a dense scan's surfaces still dense, and
then on cells of a quarter (:func:`noise_points`), as long as the busy cells of the last size
hold at least ``min_density`` points on average. A sparse stretch of surface falls apart into
lone cells as the cells shrink, so the share of lone cells asked for grows with the cell's
face: four times ``lone_share`` on half voxels, sixteen times on quarters. On the finer cells
the density asked for is that of the cells holding more than ``SPARSE_MAX_POINTS`` points
(the surfaces): noise dense enough to need them fills so many finer cells with a point each
that the mean over all busy cells falls below ``min_density`` (20 % of uniform points in a
300 k-point scan of synthetic_00: 2.9 points per busy half voxel, 6.9 in those holding more
than two), while a clean scan's surfaces stay dense. Clouds that are not noisy at any of
these sizes keep their occupancy exactly, so the step changes nothing on the benchmark's scans.
"""

from __future__ import annotations

import numpy as np

SPARSE_MAX_POINTS = 2
"""A busy cell with more points than this is never taken for noise."""
SPARSE_NEIGHBOUR_FACTOR = 2.0
"""A sparse cell is noise when its 26 neighbours hold fewer than this many times
``min_density`` points."""
FINER_MIN_SPARSE_SHARE = 0.1
"""The finer cells are looked at only when at least this share of the busy voxels hold at most
``SPARSE_MAX_POINTS`` points: noise dense enough that its voxels touch fills many voxels with a
point or two (19-77 % of the busy voxels in the dense noisy scans measured), a clean dense scan
few (3.5-6.3 %), so the finer looks cost it nothing."""
SPARSE_NOISE_MAX_NEIGHBOURS = 1.0
"""On voxels, when a noise cell expects fewer than this many sparse cells in mid-air among its 26
neighbours (26 times their share of the grid's cells), a sparse cell with two busy neighbours or
more is taken for a sparse stretch of surface and kept (module docstring)."""
MAX_FINE_CELLS = 1 << 26
"""Largest grid of finer cells looked at (a byte each, and twice that for the sums)."""


def _box_sum(a: np.ndarray, dtype) -> np.ndarray:
    """Sum of ``a`` over the 3 x 3 x 3 block around each cell (zero outside the grid).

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
        acc = out.copy()
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[axis], hi[axis] = slice(None, -1), slice(1, None)
        acc[tuple(hi)] += out[tuple(lo)]
        acc[tuple(lo)] += out[tuple(hi)]
        out = acc
    return out


def cell_counts(shape: tuple[int, int, int], cell_of_point: np.ndarray,
                chunk: int = 1 << 24) -> np.ndarray:
    """Points per cell, clipped to 255.

    Parameters
    ----------
    shape : tuple of 3 int
        Grid shape (nx, ny, nz).
    cell_of_point : (N,) int64 ndarray
        Linear (C-order) cell index per point.
    chunk : int
        Cells counted at a time (bounds the int64 temporary of ``np.bincount``).

    Returns
    -------
    (nx, ny, nz) uint8 ndarray
    """
    n = int(np.prod(shape))
    if n <= chunk:
        return np.minimum(np.bincount(cell_of_point, minlength=n), 255).astype(
            np.uint8).reshape(shape)
    counts = np.empty(n, dtype=np.uint8)
    for lo in range(0, n, chunk):
        hi = min(lo + chunk, n)
        inside = cell_of_point[(cell_of_point >= lo) & (cell_of_point < hi)] - lo
        counts[lo:hi] = np.minimum(np.bincount(inside, minlength=hi - lo), 255)
    return counts.reshape(shape)


def noise_statistics(counts: np.ndarray, n_points: int) -> tuple[float, float]:
    """Share of lone busy cells and mean points per busy cell of a grid (module docstring).

    Parameters
    ----------
    counts : (nx, ny, nz) uint8 ndarray
        Points per cell (:func:`cell_counts`).
    n_points : int
        Points in the grid (the counts are clipped, the mean is not).

    Returns
    -------
    lone_share : float
        Share of the busy cells that hold one point and have at most one busy cell among the
        26 around them.
    mean_points : float
        Mean points per busy cell.
    """
    busy = counts > 0
    n_busy = int(np.count_nonzero(busy))
    if n_busy == 0:
        return 0.0, 0.0
    neighbours = _box_sum(busy, np.uint8)       # includes the cell itself
    lone = (counts == 1) & (neighbours <= 2)
    return float(np.count_nonzero(lone)) / n_busy, n_points / n_busy


def noise_cells(counts: np.ndarray, n_points: int, lone_share: float,
                min_density: float) -> np.ndarray:
    """Busy cells taken for uniform noise; none unless the grid is noisy (module docstring).

    Parameters
    ----------
    counts : (nx, ny, nz) uint8 ndarray
        Points per cell (:func:`cell_counts`).
    n_points : int
        Points in the grid.
    lone_share : float
        Least share of lone busy cells of a noisy grid, in (0, 1].
    min_density : float [points per busy cell]
        Least mean number of points per busy cell of a noisy grid.

    Returns
    -------
    (nx, ny, nz) bool ndarray
        True for the busy cells whose points are noise.
    """
    noisy, _ = _noise_test(counts, n_points, lone_share, min_density)
    return np.zeros(counts.shape, dtype=bool) if noisy is None else noisy


def _noise_test(counts: np.ndarray, n_points: int, lone_share: float,
                min_density: float, finer: bool = False) -> tuple[np.ndarray | None, float]:
    """The noise cells of a noisy grid (None for a grid that is not) and its mean points.

    ``finer``: the cells are finer than a voxel (module docstring). The density gate then
    reads the mean points of the cells holding more than ``SPARSE_MAX_POINTS`` instead of the
    mean over all busy cells, and the noise cells are found without the sparse-noise rule.
    """
    share, mean_points = noise_statistics(counts, n_points)
    if share < lone_share:
        return None, mean_points
    density = mean_points
    if finer:                                     # only on a grid with enough lone cells
        dense = counts[counts > SPARSE_MAX_POINTS]
        density = float(dense.mean()) if len(dense) else 0.0
    if density < min_density:
        return None, mean_points
    return _sparse_in_mid_air(counts, min_density, finer), mean_points


def _sparse_in_mid_air(counts: np.ndarray, min_density: float,
                       finer: bool = False) -> np.ndarray:
    """The noise cells of a noisy grid (module docstring), as a bool array.

    Busy cells of at most SPARSE_MAX_POINTS points whose 26 neighbours hold fewer than
    ``SPARSE_NEIGHBOUR_FACTOR * min_density`` points. On voxels (not ``finer``), when these
    cells are so few that a cell of noise expects fewer than
    :data:`SPARSE_NOISE_MAX_NEIGHBOURS` of them among its 26 neighbours, only those with at
    most one busy neighbour: the others continue a sparse surface.
    """
    busy = counts > 0
    around = _box_sum(counts, np.uint16) - counts
    sparse = (busy & (counts <= SPARSE_MAX_POINTS)
              & (around < SPARSE_NEIGHBOUR_FACTOR * min_density))
    expected = 26.0 * np.count_nonzero(sparse) / sparse.size
    if not finer and expected < SPARSE_NOISE_MAX_NEIGHBOURS:
        sparse &= _box_sum(busy, np.uint8) <= 2          # itself and at most one neighbour
    return sparse


def noise_points(points: np.ndarray, origin: np.ndarray, voxel_size: float,
                 shape: tuple[int, int, int], point_voxel: np.ndarray, lone_share: float,
                 min_density: float,
                 counts: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """Which points are uniform noise, looked for on voxels, then on halves and quarters.

    The cells of edge ``voxel_size / k``, k = 1, 2, 4, are tried in turn, each finer one while
    the busy cells of the last hold at least ``min_density`` points on average and the grid has
    at most :data:`MAX_FINE_CELLS` cells, and only when at least
    :data:`FINER_MIN_SPARSE_SHARE` of the busy voxels are sparse; the first on which the cloud
    is noisy decides. On the cells of edge ``voxel_size / k`` the share of lone cells asked for
    is ``k**2 * lone_share``.

    Parameters
    ----------
    points : (N, 3) float ndarray [m]
    origin : (3,) float ndarray [m]
        Corner of the voxel grid.
    voxel_size : float [m]
    shape : tuple of 3 int
        Voxel grid shape.
    point_voxel : (N,) int64 ndarray
        Linear voxel index per point.
    lone_share, min_density : float
        See :func:`noise_cells`.
    counts : (nx, ny, nz) uint8 ndarray, optional
        Points per voxel (:func:`cell_counts` of ``point_voxel``), when the caller has them.

    Returns
    -------
    noise : (N,) bool ndarray
        True for the points of noise cells; all False when the cloud is not noisy.
    cell : float [m]
        Edge of the cells on which the noise was found (0 when none was).
    """
    from .voxel_grid import cell_keys

    n = len(points)
    none = np.zeros(n, dtype=bool), 0.0
    if counts is None:
        counts = cell_counts(shape, point_voxel)
    noisy, mean_points = _noise_test(counts, n, lone_share, min_density)
    if noisy is not None:
        return noisy.ravel()[point_voxel], voxel_size
    busy = counts > 0
    if mean_points < min_density or np.count_nonzero(busy & (counts <= SPARSE_MAX_POINTS)) < \
            FINER_MIN_SPARSE_SHARE * np.count_nonzero(busy):
        return none
    del counts, busy
    for k in (2, 4):
        fine = tuple(k * int(d) for d in shape)
        if int(np.prod(fine)) > MAX_FINE_CELLS:
            break
        key = cell_keys(points, origin, voxel_size / k, fine)
        # a sparse surface falls apart into lone cells as the cells shrink: its share of lone
        # cells grows about as the cell's face shrinks (clean scans: up to 1.0 % of the voxels,
        # up to 4.8 % of the half voxels), so the share asked for grows as k**2
        noisy, mean_points = _noise_test(cell_counts(fine, key), n,
                                         min(1.0, lone_share * k * k), min_density,
                                         finer=True)
        if noisy is not None:
            return noisy.ravel()[key], voxel_size / k
        # a busy cell holds at least one busy cell of half its edge, so the finer grid's mean
        # is at most this one's: below min_density, no finer grid can be noisy either
        if mean_points < min_density:
            break
    return none
