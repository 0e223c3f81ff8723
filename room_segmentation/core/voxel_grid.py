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
    # one matrix-vector product flags every row holding a NaN or an infinity (and finite rows
    # whose sum overflows, which are checked exactly): a fifth of the time of isfinite().all()
    with np.errstate(over='ignore', invalid='ignore'):
        keep = np.isfinite(pts @ np.ones(3))
    if keep.all():
        return pts, keep
    suspect = np.flatnonzero(~keep)
    keep[suspect] = np.isfinite(pts[suspect]).all(axis=1)
    return pts[keep], keep


def column_bounds(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-axis minimum and maximum of ``points`` ((N, 3) float [m]) : two (3,) arrays.

    Column by column: ten times faster than ``points.min(axis=0)`` on an (N, 3) C-order array.
    """
    lo = np.array([points[:, k].min() for k in range(3)])
    hi = np.array([points[:, k].max() for k in range(3)])
    return lo, hi


def cell_keys(points: np.ndarray, origin: np.ndarray, cell: float,
              dims: tuple[int, int, int], chunk: int = 1 << 18) -> np.ndarray:
    """Linear (C-order) index of the cube of edge ``cell`` holding each point.

    ``floor((p - origin) / cell)`` per axis, clipped to ``[0, dims)``; one axis at a time and
    ``chunk`` points at a time, so the temporaries stay in the processor's cache (on 3e7
    points a tenth of the time of the vectorised form, with the same float64 arithmetic).

    Parameters
    ----------
    points : (N, 3) float ndarray [m]
    origin : (3,) float [m]
        Corner of cube (0, 0, 0).
    cell : float [m]
    dims : (3,) int
        Cubes per axis; their product must fit in int64.
    chunk : int
        Points per block of work.

    Returns
    -------
    (N,) int64 ndarray
    """
    out = np.empty(len(points), dtype=np.int64)
    for start in range(0, len(points), chunk):
        part = points[start:start + chunk]
        key = out[start:start + chunk]
        key[:] = 0
        for axis in range(3):
            c = part[:, axis] - origin[axis]
            c /= cell
            np.floor(c, out=c)
            index = c.astype(np.int64)
            np.clip(index, 0, int(dims[axis]) - 1, out=index)
            if axis:
                key *= int(dims[axis])
            key += index
    return out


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
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    from .cells import symmetric_graph

    n = len(points)
    if gap <= 0 or n == 0:
        return np.ones(n, dtype=bool)
    lo, hi = column_bounds(points)
    cubes, cube_of, counts = _bin_cubes(points, lo, np.floor((hi - lo) / gap) + 1, gap)
    if len(cubes) == 1:
        return np.ones(n, dtype=bool)
    pairs = cKDTree(cubes).query_pairs(np.sqrt(3.0) + 1e-6, output_type='ndarray')
    graph = symmetric_graph(len(cubes), pairs[:, 0], pairs[:, 1], np.ones(len(pairs)))
    _, component = connected_components(graph, directed=False)
    size = np.bincount(component, weights=counts)
    keep_component = (size >= min_fraction * n) | (size == size.max())
    if size[keep_component].sum() < 0.5 * n:      # no main body: sparse all over (or in mm)
        return np.ones(n, dtype=bool)
    return keep_component[component[cube_of]]


def _bin_cubes(points: np.ndarray, lo: np.ndarray, dims: np.ndarray, gap: float
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The occupied cubes of edge ``gap`` from corner ``lo``, each point's cube, the counts.

    Returns
    -------
    cubes : (M, 3) int64 or float64 ndarray
        Cube coordinates (float for absurd extents, whose count of cubes overflows int64).
    cube_of : (N,) int64 ndarray
        Index into ``cubes`` of each point's cube.
    counts : (M,) int64 ndarray
    """
    if float(np.prod(dims)) >= 2.0 ** 62:                        # absurd extents only
        cube = np.floor((points - lo) / gap)
        cubes, cube_of, counts = np.unique(cube, axis=0, return_inverse=True,
                                           return_counts=True)
        return cubes, cube_of.ravel(), counts
    shape = tuple(int(d) for d in dims)
    key = cell_keys(points, lo, gap, shape)
    if int(np.prod(shape)) <= 50_000_000:                        # a dense count is linear
        counts = np.bincount(key, minlength=int(np.prod(shape)))
        present = np.flatnonzero(counts)
        rank = np.zeros(len(counts), dtype=np.int64)
        rank[present] = np.arange(len(present))
        keys, cube_of, counts = present, rank[key], counts[present]
    else:
        keys, cube_of, counts = np.unique(key, return_inverse=True, return_counts=True)
    cubes = np.column_stack(np.unravel_index(keys, shape))
    return cubes.astype(np.int64), cube_of.ravel(), counts


def _floor_height(z: np.ndarray, zmin: float, zmax: float, bin_size: float = 0.01,
                  dense_share: float = 0.2) -> float:
    """Height [m] of the floor: the bottom of the lowest dense ``bin_size`` of height.

    Dense = at least ``dense_share`` of the points of the densest bin (floor and ceiling are
    the densest horizontal surfaces of an indoor scan).  Bins lie at multiples of
    ``bin_size``, so the answer does not depend on stray points below the floor.  ``zmin`` and
    ``zmax`` are the bounds of ``z`` (the caller has them already).
    """
    first = np.floor(zmin / bin_size)
    n_bins = int(np.floor(zmax / bin_size) - first) + 1
    if n_bins > 10_000_000:                       # absurd heights: no floor to look for
        return zmin
    counts = np.zeros(n_bins, dtype=np.int64)
    chunk = 1 << 18 if n_bins <= 100_000 else len(z)      # cache-sized blocks of points
    for start in range(0, len(z), chunk):
        part = z[start:start + chunk] / bin_size
        np.floor(part, out=part)
        part -= first
        index = np.clip(part.astype(np.int64), 0, n_bins - 1)
        counts += np.bincount(index, minlength=n_bins)
    return float((first + np.flatnonzero(counts >= dense_share * counts.max())[0]) * bin_size)


def _wall_phase(points: np.ndarray, floor: float, voxel_size: float, steps: int = 6,
                max_cells: int = 40_000_000) -> np.ndarray:
    """x/y offset [m] of the voxel columns that packs the walls into the fewest columns.

    The points between 0.9 m and 1.8 m above the floor (walls, cupboards; no floor or
    ceiling) are binned on a grid ``steps`` times finer than the voxels.  For the x offset,
    each of the ``steps`` candidates is scored by the number of distinct (voxel column in x,
    fine row in y) cells holding a point, and likewise for y.  A wall split across two columns
    by an unlucky offset is one voxel thicker, and a door between two such walls one voxel
    narrower.  Equal scores are broken by taking the middle of the longest cyclic run of best
    offsets, so the choice depends on the building only: translating the cloud moves the grid
    with it (to within ``voxel_size / steps``).

    Parameters
    ----------
    points : (N, 3) float ndarray [m]
    floor : float [m]
    voxel_size : float [m]

    Returns
    -------
    (2,) float ndarray [m]
        Offsets in [0, voxel_size) of the column boundaries from multiples of ``voxel_size``.
    """
    band = points[(points[:, 2] >= floor + 0.9) & (points[:, 2] <= floor + 1.8), :2]
    fine = voxel_size / steps
    if len(band) == 0:
        return np.zeros(2)
    first = (np.floor(band.min(axis=0) / voxel_size) * steps).astype(np.int64)
    ij = np.floor(band / fine).astype(np.int64) - first + steps
    shape = ij.max(axis=0) + 1 + steps
    if int(np.prod(shape)) > max_cells:
        return np.zeros(2)
    occupied = np.zeros(tuple(int(v) for v in shape), dtype=bool)
    occupied[ij[:, 0], ij[:, 1]] = True
    offsets = np.zeros(2)
    for axis in (0, 1):
        image = occupied if axis == 0 else occupied.T
        scores = []
        for a in range(steps):
            sub = image[a:]
            n = (sub.shape[0] // steps) * steps
            scores.append(int(sub[:n].reshape(n // steps, steps, -1).any(axis=1).sum()))
        offsets[axis] = _middle_of_best_run(np.asarray(scores)) * fine
    return offsets


def _middle_of_best_run(scores: np.ndarray) -> int:
    """Index in the middle of the longest cyclic run of minimal ``scores`` (0 if all equal)."""
    best = scores == scores.min()
    n = len(scores)
    if best.all():
        return 0
    start = int(np.flatnonzero(~best)[0])                # a run never wraps past this
    order = (np.arange(n) + start) % n
    run_start, run_len, best_start, best_len = 0, 0, 0, 0
    for k, i in enumerate(order):
        if best[i]:
            if run_len == 0:
                run_start = k
            run_len += 1
            if run_len > best_len:
                best_start, best_len = run_start, run_len
        else:
            run_len = 0
    return int(order[best_start + (best_len - 1) // 2])


def make_grid(points: np.ndarray, voxel_size: float, max_voxels: int,
              phase: str = 'walls') -> VoxelGrid:
    """The voxel grid spanning the bounding box of ``points`` (§3.1).

    Where the voxel boundaries fall decides how many voxels a wall covers, and so whether a
    door is four or five voxels wide; a sub-voxel shift of the whole cloud changes rooms.
    With ``phase='walls'`` the x/y boundaries lie at the offset that packs the walls into the
    fewest columns (:func:`_wall_phase`): it belongs to the building, so a translated cloud
    gives the same voxels.  With ``phase='origin'`` they lie at multiples of ``voxel_size``
    in the cloud's coordinates.  Either way dropping or adding far points never moves the
    voxels of the rest of the cloud (the corner moves by whole voxels).  Along z
    the layers are aligned to the floor: the lowest dense surface lies a quarter layer above
    the bottom of a layer (the floor of :func:`_floor_height`); a few stray points below the
    floor add layers but do not shift them.

    Parameters
    ----------
    points : (N, 3) float ndarray [m]
        Finite points.
    voxel_size : float [m]
    max_voxels : int
        Refuse grids larger than this (a stray point kilometres away would otherwise
        allocate an enormous grid).
    phase : {'walls', 'origin'}
    """
    lo = np.empty(3)
    low, hi = column_bounds(points)
    floor = _floor_height(points[:, 2], float(low[2]), float(hi[2]))
    offset = _wall_phase(points, floor, voxel_size) if phase == 'walls' else np.zeros(2)
    lo[:2] = np.floor((low[:2] - offset) / voxel_size) * voxel_size + offset
    lo[:2] = np.minimum(lo[:2], low[:2])
    # floor a quarter layer above the bottom of a layer (room for range noise); stray points
    # below it add whole layers
    ref = floor - 0.25 * voxel_size
    lo[2] = ref - float(np.ceil(max(0.0, ref - float(low[2])) / voxel_size)) * voxel_size
    shape = tuple(int(v) for v in np.floor((hi - lo) / voxel_size).astype(np.int64) + 1)
    n_voxels = int(np.prod(np.asarray(shape, dtype=np.int64)))
    if n_voxels > max_voxels:
        extent = ' x '.join(f'{v:.1f}' for v in hi - lo)
        hint = ('; coordinates in centimetres or millimetres? convert them to metres'
                if float(np.max(hi - lo)) > 500.0 else '')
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
    return cell_keys(points, grid.origin, grid.voxel_size, grid.shape)


def occupied_at(grid: VoxelGrid, occupied: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Whether the voxel of each point is busy.

    Parameters
    ----------
    grid : VoxelGrid
    occupied : (nx, ny, nz) bool ndarray
    points : (M, 3) float ndarray [m]
        Points inside the grid's bounding box (those outside take the nearest voxel).

    Returns
    -------
    (M,) bool ndarray
    """
    return occupied.ravel()[voxel_indices(grid, points)]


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
