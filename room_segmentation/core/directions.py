"""§3.1 Dominant directions: a Mixture-of-Manhattan-Frames style clustering of normals.

The paper estimates the main directions with the Mixture of Manhattan Frames (MMF, ref. [13]),
"essentially a formulation of K-means clustering on a hypersphere" that may find more than
three directions. We cluster surface normals as *axes* (n and -n are the same direction) with
spherical k-means, move each axis to the mode of the normals around it (mean shift), and take
the two largest near-horizontal axes as dom1 and dom2, their yaws rounded to 0.01 deg. Nothing
assumes the axes are orthogonal or aligned with x/y. The normals are sampled by position, so
the same surfaces give the same directions whatever the order or the precision of the points.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np


def estimate_normals(points: np.ndarray, radius: float, max_nn: int,
                     max_samples: int, with_positions: bool = False
                     ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Unit surface normals of a subsample of ``points``.

    The subsample is chosen by position, not by index: the cloud is cut into cells of
    ``radius / 4``, and a cell is kept when a fixed hash of its integer coordinates falls
    below the share that leaves about ``4 * max_samples`` points (then ``max_samples``
    normals). The same surfaces give the same cells whatever the order or the count of the
    points, so a point that moves by a hundredth of a millimetre, or one point more, changes
    one cell at most, not the whole draw.

    Parameters
    ----------
    points : (N, 3) float ndarray [m]
    radius : float [m]
        Neighbourhood radius of the local plane fit (open3d hybrid search).
    max_nn : int
        Most neighbours per fit.
    max_samples : int
        Normals returned at most.
    with_positions : bool
        Also return where each normal lies.

    Returns
    -------
    normals : (M, 3) float64 ndarray
        Unit normals (sign arbitrary), M <= max_samples.
    positions : (M, 3) float64 ndarray [m]
        Only with ``with_positions``: the mean point of each normal's cell.
    """
    import open3d as o3d

    cell = radius / 4.0
    points = np.asarray(points, dtype=np.float64)
    # the normals only need to represent surface area evenly: whole cells, chosen by hash
    if len(points) > 4 * max_samples:
        share = _HASH_RANGE * (4 * max_samples / len(points))
        keep = np.concatenate([
            _cell_hash(np.floor(points[i:i + _CHUNK] / cell).astype(np.int64)) < share
            for i in range(0, len(points), _CHUNK)])
        points = points[keep]
    if len(points) == 0:
        return (np.zeros((0, 3)), np.zeros((0, 3))) if with_positions else np.zeros((0, 3))
    centres, cells = _cell_centres(points, cell)
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(centres))
    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=radius, max_nn=max_nn))
    normals = np.asarray(cloud.normals)
    norms = np.linalg.norm(normals, axis=1)
    ok = np.isfinite(normals).all(axis=1) & (norms > 0.5)
    normals, cells, centres = normals[ok] / norms[ok, None], cells[ok], centres[ok]
    if len(normals) > max_samples:
        keep = np.sort(np.argsort(_cell_hash(cells), kind='stable')[:max_samples])
        normals, centres = normals[keep], centres[keep]
    return (normals, centres) if with_positions else normals


def _cell_centres(points: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """The mean point of each occupied cell of a fixed grid (edge ``cell``, corner at 0).

    Returns
    -------
    centres : (C, 3) float64 [m]
        In the lexicographic order of the cells, whatever the order of ``points``.
    cells : (C, 3) int64
        Integer coordinates of each cell.
    """
    ijk = np.floor(points / cell).astype(np.int64)
    lo = ijk.min(axis=0)
    span = ijk.max(axis=0) - lo + 1
    flat = ((ijk[:, 0] - lo[0]) * span[1] + (ijk[:, 1] - lo[1])) * span[2] + (ijk[:, 2] - lo[2])
    _, first, inverse = np.unique(flat, return_index=True, return_inverse=True)
    counts = np.bincount(inverse)
    centres = np.column_stack([np.bincount(inverse, weights=points[:, d]) for d in range(3)])
    return centres / counts[:, None], ijk[first]


_CHUNK = 1 << 22
_HASH_RANGE = 2 ** 32


def _cell_hash(ijk: np.ndarray) -> np.ndarray:
    """(N,) int64 in [0, 2**32): a fixed pseudo-random value per integer cell (N, 3)."""
    h = (ijk[:, 0] * 73856093) ^ (ijk[:, 1] * 19349663) ^ (ijk[:, 2] * 83492791)
    h = (h ^ (h >> 13)) * 0x5BD1E995
    return (h ^ (h >> 15)) & (_HASH_RANGE - 1)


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


def refine_axes(normals: np.ndarray, axes: np.ndarray, counts: np.ndarray, cone_deg: float,
                iterations: int = 50) -> tuple[np.ndarray, np.ndarray]:
    """Move each axis to the densest direction of the normals around it (a mode, §3.1).

    A k-means centre is the mean of every normal assigned to it, so the normals of furniture,
    stair-stepped walls and noise that fall in its cluster pull it off the walls by a degree
    or more (0.5-3 deg on the ipa maps), and which of them fall in it depends on the draw. Mean
    shift on the projective sphere with a flat kernel finds the mode instead: the axis becomes
    the principal axis of the normals within ``cone_deg`` of it, until it stops moving. The
    clusters keep their support, so the choice of dom1 and dom2 stays that of the k-means;
    clusters whose axes reach the same mode become one, with their supports added.

    Parameters
    ----------
    normals : (M, 3) float ndarray
        Unit vectors (sign arbitrary).
    axes : (K, 3) float ndarray
        Starting axes, sorted by decreasing support, e.g. from :func:`spherical_axis_kmeans`.
    counts : (K,) int ndarray
        Support of each axis.
    cone_deg : float [deg]
        Half-angle of the kernel.
    iterations : int
        Most mean-shift steps per axis.

    Returns
    -------
    axes : (K', 3) float64 ndarray
        Modes, sorted by decreasing support (ties: the order of the input).
    counts : (K',) int64 ndarray
        Support of each mode.
    """
    cos_cone = np.cos(np.radians(cone_deg))
    modes, support = [], []
    for axis, count in zip(np.asarray(axes, dtype=np.float64), counts):
        for _ in range(iterations):
            near = normals[np.abs(_dots(normals, axis[None])[:, 0]) >= cos_cone]
            if len(near) < 3:
                break
            _, vecs = np.linalg.eigh(near.T @ near)
            new = vecs[:, -1] * (1.0 if vecs[:, -1] @ axis >= 0 else -1.0)
            moved = np.linalg.norm(new - axis)
            axis = new
            if moved < 1e-12:
                break
        same = [k for k, m in enumerate(modes) if abs(axis @ m) >= cos_cone]
        if same:
            support[same[0]] += int(count)             # the same mode again
            continue
        modes.append(axis)
        support.append(int(count))
    if not modes:
        return np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    support = np.asarray(support, dtype=np.int64)
    order = np.argsort(-support, kind='stable')
    return np.asarray(modes)[order], support[order]


def snap_yaw(direction: np.ndarray, step_deg: float) -> np.ndarray:
    """The horizontal unit vector of an axis, its yaw in [0, 180) rounded to ``step_deg``.

    The digital rays of Eq. (1) and the wall lines step by ``round(slope * i)``: a yaw that
    differs in its last bits (another CPU's rounding, the cloud saved as float32) would move
    some of those steps. Rounded, it does not, unless it lies on a rounding boundary. An axis
    and its opposite are one axis, so the yaw is taken modulo 180 deg first.
    """
    yaw = np.degrees(np.arctan2(direction[1], direction[0])) % 180.0
    yaw = (np.round(yaw / step_deg) * step_deg) % 180.0
    rad = np.radians(yaw)
    return np.array([np.cos(rad), np.sin(rad), 0.0])


UP_CONE_DEG = 20.0
"""Half-angle [deg] of the cone around an axis in which a normal counts as facing along it."""
UP_MIN_RATIO = 0.6
"""A cloud is taken for one whose up axis is not z when fewer normals face along z than this
share of those facing along x or y (docs/method.md, "Up axis")."""
UP_MIN_SHARE = 0.12
"""... or when fewer than this share of all normals face along z at all: a cloud of walls
alone, whose walls need not face x or y (docs/method.md, "Up axis")."""
PLANE_BAND = 0.25
"""Thickness [m] of the band of offsets that counts as one plane (:func:`largest_planes`)."""
PLANE_MIN_RATIO = 0.8
"""... or when the largest plane facing z is smaller than this share of the largest facing x
or y (docs/method.md, "Up axis")."""


def up_axis_shares(normals: np.ndarray) -> np.ndarray:
    """Share of the normals within ``UP_CONE_DEG`` of x, y and z.

    Parameters
    ----------
    normals : (M, 3) float ndarray
        Unit normals (sign arbitrary), M >= 1.

    Returns
    -------
    (3,) float ndarray
    """
    cos_cone = np.cos(np.radians(UP_CONE_DEG))
    return (np.abs(np.asarray(normals)) >= cos_cone).mean(axis=0)


def largest_planes(normals: np.ndarray, positions: np.ndarray,
                   band: float = PLANE_BAND) -> np.ndarray:
    """Share of the normals in the largest plane facing along x, y and z.

    The normals within ``UP_CONE_DEG`` of an axis are binned by offset in bins of half of
    ``band``; the largest plane is the fullest pair of neighbouring bins. The offset is read
    along the axis and along the mean of those normals (so a floor tilted by a few degrees
    stays one plane), and the larger count is kept. The normals sample the surface evenly
    (:func:`estimate_normals`), so the shares are shares of area: on an upright indoor scan
    the floor (or the ceiling) of the whole storey is its largest plane, larger than the
    longest wall wherever the building is deeper than it is high.

    Parameters
    ----------
    normals : (M, 3) float ndarray
        Unit normals (sign arbitrary), M >= 1.
    positions : (M, 3) float ndarray [m]
        Where each normal lies.
    band : float [m]

    Returns
    -------
    (3,) float ndarray
        For x, y and z: the normals in that axis's largest plane over M.
    """
    normals, positions = np.asarray(normals), np.asarray(positions)
    cos_cone = np.cos(np.radians(UP_CONE_DEG))
    out = np.zeros(3)
    for a in range(3):
        facing = np.abs(normals[:, a]) >= cos_cone
        if not facing.any():
            continue
        oriented = normals[facing] * np.sign(normals[facing, a])[:, None]
        mean = oriented.mean(axis=0)
        for offsets in (positions[facing, a], positions[facing] @ (mean / np.linalg.norm(mean))):
            counts = np.bincount(np.floor((offsets - offsets.min()) / (band / 2)).astype(np.int64))
            pairs = counts[:-1] + counts[1:] if len(counts) > 1 else counts
            out[a] = max(out[a], pairs.max() / len(normals))
    return out


def up_axis_warning(normals: np.ndarray, positions: np.ndarray | None = None) -> str | None:
    """A one-line warning when the cloud may lie on its side, or has nothing facing up.

    A y-up cloud read as z-up lies on its side; walls alone have nothing facing up. Three
    cues, each measured over the benchmark's scans, their perturbations and other scanners
    (bench/gates.py; docs/method.md, "Up axis"):

    * how many surfaces face up (:func:`up_axis_shares`): floors and ceilings hold the largest
      share of an indoor scan's surface; the normals within 20 deg of z outnumber those along
      x or y 1.22 times or more upright (0.64 with the floor left out), 0.05-0.75 on its side.
      Under ``UP_MIN_RATIO`` (0.6) it warns; walls alone (no floor, no ceiling) mostly do too.
    * how large the largest plane facing up is (:func:`largest_planes`, with ``positions``):
      the floor or the ceiling of a whole storey is larger than its longest wall wherever the
      building is deeper than it is high; upright at least 1.50 times the largest plane facing
      x or y (0.94 with the floor left out), on its side at most 0.29 (0.65 for two evenly
      sampled 5 x 4 m rooms). Under ``PLANE_MIN_RATIO`` (0.8) it warns; this one also tells
      small rooms and robots' scans on their side, whose shares stay above 0.6.
    * how many normals face up at all: under ``UP_MIN_SHARE`` (0.12) of them the cloud has
      neither floor nor ceiling (walls alone: 0.01-0.08; upright with a floor or a ceiling at
      least 0.17), which the two ratios miss when its walls face neither x nor y. The
      pipeline then lays a floor inside the walls (:func:`.interior.lay_floor_inside_walls`).

    Parameters
    ----------
    normals : (M, 3) float ndarray
        Unit normals (sign arbitrary), as from :func:`estimate_normals`.
    positions : (M, 3) float ndarray [m], optional
        Where each normal lies (``estimate_normals(..., with_positions=True)``); without it
        the plane cue is not used.

    Returns
    -------
    str or None
    """
    if len(normals) == 0:
        return None
    share = up_axis_shares(normals)
    side = int(np.argmax(share[:2]))
    few = share[2] < UP_MIN_RATIO * share[side]
    planes = None if positions is None else largest_planes(normals, positions)
    small = planes is not None and planes[2] < PLANE_MIN_RATIO * planes[:2].max()
    if not (few or small):
        if share[2] >= UP_MIN_SHARE:
            return None
        return (f'few surfaces face up: {100 * share[2]:.0f} % of the normals lie within '
                f'{UP_CONE_DEG:.0f} deg of z (a floor or a ceiling gives at least '
                f'{100 * UP_MIN_SHARE:.0f} %); a cloud of walls with no floor and no ceiling is '
                'segmented on a floor laid inside its walls, and its points label only the '
                "floor next to them; if the cloud is y-up, pass --up y (node: up_axis 'y')")
    if small and not few:
        side = int(np.argmax(planes[:2]))
    axis = 'xy'[side]
    fix = "pass --up y (node: up_axis 'y')" if axis == 'y' else 'rotate it z-up'
    plane = ('' if planes is None else
             f'; its largest plane facing z holds {100 * planes[2]:.0f} % of them, facing '
             f'{axis} {100 * planes[side]:.0f} %')
    return (f'the cloud may lie on its side: {100 * share[2]:.0f} % of the normals lie within '
            f'{UP_CONE_DEG:.0f} deg of z, {100 * share[side]:.0f} % of {axis}{plane}; if the '
            f'cloud is {axis}-up, {fix} (a cloud of walls with no floor or ceiling looks the '
            'same)')


def estimate_dominant_directions(points: np.ndarray, params, rng: np.random.Generator,
                                 warn: Callable[[str], None] | None = None) -> np.ndarray:
    """dom1 and dom2 of a cloud: normals, spherical k-means, modes, horizontal selection (§3.1).

    Parameters
    ----------
    points : (N, 3) float ndarray [m]
    params : SegmentationParams
    rng : numpy.random.Generator
    warn : callable, optional
        Called with :func:`up_axis_warning`'s line when it gives one.

    Returns
    -------
    (2, 3) float64 ndarray
        Horizontal unit vectors dom1 and dom2, their yaws multiples of ``YAW_STEP_DEG``.
    """
    return directions_and_up_share(points, params, rng, warn)[0]


def directions_and_up_share(points: np.ndarray, params, rng: np.random.Generator,
                            warn: Callable[[str], None] | None = None,
                            on_surface: Callable[[np.ndarray], np.ndarray] | None = None
                            ) -> tuple[np.ndarray, float]:
    """:func:`estimate_dominant_directions`, and the share of the normals that face up.

    Parameters
    ----------
    points, params, rng, warn
        As for :func:`estimate_dominant_directions`.
    on_surface : callable, optional
        ``(M, 3) positions [m] -> (M,) bool``: whether a normal lies on a sampled surface
        (``pipeline.voxelize``: in a busy voxel left after the uniform noise). The up share
        and the warning read only those normals: the normal of a noise point in mid-air, fitted
        to a handful of scattered neighbours, points anywhere, and 5 % of uniform points
        lifted the up share of a band of walls from 0.00 to 0.16. dom1 and dom2 read every
        normal, as before.

    Returns
    -------
    dom : (2, 3) float64 ndarray
        dom1 and dom2.
    up_share : float in [0, 1]
        Share of the normals within ``UP_CONE_DEG`` of z (:func:`up_axis_shares`; 0 without
        normals): under ``UP_MIN_SHARE`` the cloud has neither floor nor ceiling.
    """
    found = cloud_normals(points, params, on_surface)
    up_share = float(up_axis_shares(found.surface)[2]) if len(found.surface) else 0.0
    if warn is not None:
        message = up_axis_warning(found.surface, found.where)
        if message is not None:
            warn(message)
    return _directions_of_normals(found.normals, params, rng), up_share


class CloudNormals(NamedTuple):
    """The normals of §3.1 and those of them that the up-axis cues read."""

    normals: np.ndarray
    """(M, 3) every normal estimated (dom1 and dom2 read these)."""
    surface: np.ndarray
    """(M', 3) those on sampled surfaces (:func:`up_axis_shares`, :func:`up_axis_warning`)."""
    where: np.ndarray
    """(M', 3) [m] where each of ``surface`` lies."""


def cloud_normals(points: np.ndarray, params,
                  on_surface: Callable[[np.ndarray], np.ndarray] | None = None) -> CloudNormals:
    """The normals of ``points`` as §3.1 estimates them, and those ``on_surface`` keeps.

    Parameters
    ----------
    points : (N, 3) float ndarray [m]
    params : SegmentationParams
        ``normal_radius``, ``normal_max_nn``, ``direction_max_samples``.
    on_surface : callable, optional
        See :func:`directions_and_up_share`; None keeps every normal.
    """
    normals, positions = estimate_normals(points, params.normal_radius, params.normal_max_nn,
                                          params.direction_max_samples, with_positions=True)
    return CloudNormals(normals, *surface_normals(normals, positions, on_surface))


def surface_normals(normals: np.ndarray, positions: np.ndarray,
                    on_surface: Callable[[np.ndarray], np.ndarray] | None
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The normals (M', 3) and positions (M', 3) [m] that ``on_surface`` keeps (all if None)."""
    if on_surface is None or len(normals) == 0:
        return normals, positions
    keep = np.asarray(on_surface(positions), dtype=bool)
    return normals[keep], positions[keep]


def _directions_of_normals(normals: np.ndarray, params, rng: np.random.Generator) -> np.ndarray:
    """dom1 and dom2 from the unit normals (k-means, modes, horizontal selection, yaw step)."""
    if len(normals) < params.direction_clusters:
        return np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    axes, counts = spherical_axis_kmeans(normals, params.direction_clusters, rng)
    if params.direction_mode_cone_deg > 0:
        axes, counts = refine_axes(normals, axes, counts, params.direction_mode_cone_deg)
    dom = dominant_directions(axes, counts, params.horizontal_max_tilt_deg,
                              params.direction_min_separation_deg)
    return np.array([snap_yaw(d, YAW_STEP_DEG) for d in dom])


YAW_STEP_DEG = 0.01
"""dom1 and dom2 are rounded to this yaw [deg]: 0.01 deg moves the end of a 100 m wall by
1.7 cm, a tenth of a voxel."""
