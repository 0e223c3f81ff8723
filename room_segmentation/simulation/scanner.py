"""Scanning a :class:`~.geometry.TriangleMesh`: physical ray casting or plain surface sampling.

``raycast`` casts a spherical pattern of rays from each scanner position with open3d's
``RaycastingScene``, so occlusion, shadows behind furniture, density falling with range and
rooms seen only through a door come out as in a real terrestrial laser scan; Gaussian range
noise is added along each ray.  ``surface`` samples the mesh uniformly by area (no occlusion;
fast, for tests).  The ground truth of a point is the owner of the triangle it lies on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import TriangleMesh

_RAY_CHUNK = 2_000_000


@dataclass(frozen=True)
class ScannerModel:
    """How the building is scanned.

    Attributes
    ----------
    kind : str
        'raycast' (physical scan) or 'surface' (uniform area sampling, no occlusion).
    range_noise : float [m]
        Standard deviation of the Gaussian range noise (raycast) or of the isotropic position
        noise (surface).
    max_range : float [m]
        Rays hitting farther than this return nothing.
    min_elevation_deg, max_elevation_deg : float [deg]
        Vertical field of view of the spherical pattern.
    """

    kind: str = 'raycast'
    range_noise: float = 0.01
    max_range: float = 60.0
    min_elevation_deg: float = -75.0
    max_elevation_deg: float = 90.0

    def __post_init__(self) -> None:
        if self.kind not in ('raycast', 'surface'):
            raise ValueError(f"scanner kind must be 'raycast' or 'surface', got {self.kind!r}")
        if self.range_noise < 0 or self.max_range <= 0:
            raise ValueError('range_noise must be >= 0 and max_range > 0')


def spherical_directions(n_rays: int, model: ScannerModel,
                         rng: np.random.Generator) -> np.ndarray:
    """Unit ray directions (n, 3) on an azimuth x elevation grid with a random phase.

    The grid has equal angular steps in azimuth and elevation, like a terrestrial scanner,
    so the point density on a surface falls with the square of the range.
    """
    return np.vstack(list(_direction_chunks(n_rays, model, rng, chunk=max(1, n_rays))))


def _direction_chunks(n_rays: int, model: ScannerModel, rng: np.random.Generator,
                      chunk: int = _RAY_CHUNK):
    """Yield the rays of :func:`spherical_directions` in blocks of whole azimuth columns."""
    span = np.deg2rad(model.max_elevation_deg - model.min_elevation_deg)
    n_el = max(2, int(round(np.sqrt(n_rays * span / (2 * np.pi)))))
    n_az = max(4, int(round(n_rays / n_el)))
    az_phase, el_phase = rng.random(), rng.random()
    el = np.deg2rad(model.min_elevation_deg) + (np.arange(n_el) + el_phase) * span / n_el
    se, ce = np.sin(el), np.cos(el)
    per_block = max(1, chunk // n_el)
    for start in range(0, n_az, per_block):
        az = (np.arange(start, min(n_az, start + per_block)) + az_phase) * (2 * np.pi / n_az)
        ca, sa = np.cos(az)[:, None], np.sin(az)[:, None]
        yield np.column_stack([(ca * ce).ravel(), (sa * ce).ravel(),
                               np.broadcast_to(se, (len(az), n_el)).ravel()])


def raycast(mesh: TriangleMesh, positions: np.ndarray, n_points: int, model: ScannerModel,
            rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cast rays from ``positions`` : (S, 3) [m] until about ``n_points`` hits in total.

    Returns
    -------
    points : (N, 3) float64 [m]
    owner : (N,) int32
        Ground-truth owner of the hit triangle.
    scanner : (N,) int32
        Index of the scanner position that produced each point.
    """
    import open3d as o3d
    import open3d.core as o3c

    positions = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    if len(positions) == 0:
        raise ValueError('no scanner position')
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3c.Tensor(mesh.vertices.astype(np.float32)),
                        o3c.Tensor(mesh.triangles.astype(np.uint32)))
    # A first coarse pass estimates the fraction of rays that hit something, so the
    # requested point count is met without a second full pass.
    probe = spherical_directions(4000, model, rng)
    hit_fraction = np.mean([
        np.mean(_cast(scene, o3c, p, probe, model.max_range)[0] < np.inf) for p in positions
    ])
    per_scanner = int(np.ceil(n_points / max(hit_fraction, 0.05) / len(positions)))
    out_points, out_owner, out_scanner = [], [], []
    for k, origin in enumerate(positions):
        for d in _direction_chunks(per_scanner, model, rng):
            t_hit, prim = _cast(scene, o3c, origin, d, model.max_range)
            ok = np.isfinite(t_hit)
            t = t_hit[ok] + rng.normal(0.0, model.range_noise, ok.sum()) \
                if model.range_noise > 0 else t_hit[ok]
            out_points.append(origin + t[:, None] * d[ok])
            out_owner.append(mesh.owner[prim[ok]])
            out_scanner.append(np.full(ok.sum(), k, dtype=np.int32))
    return (np.vstack(out_points), np.concatenate(out_owner).astype(np.int32),
            np.concatenate(out_scanner))


def _cast(scene, o3c, origin: np.ndarray, dirs: np.ndarray,
          max_range: float) -> tuple[np.ndarray, np.ndarray]:
    rays = np.empty((len(dirs), 6), dtype=np.float32)
    rays[:, :3] = origin
    rays[:, 3:] = dirs
    ans = scene.cast_rays(o3c.Tensor(rays))
    t_hit = ans['t_hit'].numpy().astype(np.float64)
    prim = ans['primitive_ids'].numpy().astype(np.int64)
    t_hit[(t_hit > max_range) | (prim < 0)] = np.inf
    prim[~np.isfinite(t_hit)] = 0
    return t_hit, prim


def sample_surface(mesh: TriangleMesh, n_points: int, model: ScannerModel,
                   rng: np.random.Generator,
                   keep: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Sample ``n_points`` uniformly by area over the triangles selected by ``keep`` : (T,) bool.

    Returns points (N, 3) float64 [m] and the owner (N,) int32 of each point's triangle.
    """
    areas = mesh.areas()
    if keep is not None:
        areas = np.where(keep, areas, 0.0)
    tri = rng.choice(len(areas), size=n_points, p=areas / areas.sum())
    v = mesh.vertices[mesh.triangles[tri]]
    r1, r2 = rng.random(n_points), rng.random(n_points)
    flip = r1 + r2 > 1.0
    r1[flip], r2[flip] = 1.0 - r1[flip], 1.0 - r2[flip]
    pts = v[:, 0] + r1[:, None] * (v[:, 1] - v[:, 0]) + r2[:, None] * (v[:, 2] - v[:, 0])
    if model.range_noise > 0:
        pts = pts + rng.normal(0.0, model.range_noise, pts.shape)
    return pts, mesh.owner[tri].astype(np.int32)
