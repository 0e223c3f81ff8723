"""Scan a :class:`~.layout.Layout` into a point cloud with a ground-truth room id per point."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import TriangleMesh, distance_to_boundary, points_in_polygon, signed_area
from .layout import Layout, build_mesh
from .scanner import ScannerModel, raycast, sample_surface


@dataclass
class SimulatedScan:
    """A simulated scan and its ground truth (world frame, z up).

    Attributes
    ----------
    points : (N, 3) float64 [m]
    gt_labels : (N,) int32
        Room id of each point; -1 = in no room (facade, door jambs, ground outside).
    scanner_positions : (S, 3) float64 [m]
        Scanner positions that were used (dropped ones excluded).
    point_scanner : (N,) int32
        Index into ``scanner_positions`` per point (-1 for the surface sampler).
    footprints : list of (K, 2) ndarray [m]
        Interior free-space polygon of every ground-truth room, world frame.
    layout : Layout
    mesh : TriangleMesh
        The mesh in the layout frame.
    """

    points: np.ndarray
    gt_labels: np.ndarray
    scanner_positions: np.ndarray
    point_scanner: np.ndarray
    footprints: list[np.ndarray]
    layout: Layout
    mesh: TriangleMesh

    @property
    def n_rooms(self) -> int:
        return len(self.footprints)

    def gt_raster(self, cell: float = 0.05,
                  origin: np.ndarray | None = None,
                  shape: tuple[int, int] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Ground-truth room id per 2D floor cell.

        Parameters
        ----------
        cell : float [m]
            Cell edge length.
        origin : (2,) ndarray [m], optional
            Corner of cell (0, 0); default: the footprints' bounding box minus one cell.
        shape : (nx, ny), optional

        Returns
        -------
        raster : (nx, ny) int32
            Room id of the room whose footprint contains the cell centre, -1 elsewhere.
            Cell (i, j) covers x in [origin[0] + i*cell, ...), y likewise.
        origin : (2,) ndarray [m]
        """
        allv = np.vstack(self.footprints)
        if origin is None:
            origin = allv.min(axis=0) - cell
        origin = np.asarray(origin, dtype=np.float64)
        if shape is None:
            shape = tuple(np.ceil((allv.max(axis=0) + cell - origin) / cell).astype(int))
        ii, jj = np.meshgrid(np.arange(shape[0]), np.arange(shape[1]), indexing='ij')
        centres = origin + (np.column_stack([ii.ravel(), jj.ravel()]) + 0.5) * cell
        raster = np.full(len(centres), -1, dtype=np.int32)
        for i, fp in enumerate(self.footprints):
            raster[(raster < 0) & points_in_polygon(centres, fp)] = i
        return raster.reshape(shape), origin


def place_scanners(layout: Layout, rng: np.random.Generator, per_room_area: float = 30.0,
                   max_per_room: int = 4, height: tuple[float, float] = (1.3, 1.7),
                   wall_clearance: float = 0.5, per_room_length: float = 9.0) -> np.ndarray:
    """Tripod positions (S, 3) [m] in the layout frame, 1..max_per_room per room.

    A room gets one tripod per ``per_room_area`` of floor or per ``per_room_length`` of its
    diagonal, whichever asks for more (a long corridor is scanned from several places, as a
    surveyor would).
    Positions are drawn at random inside each room, at least ``wall_clearance`` from its walls
    and outside every furniture footprint, below the ceiling.
    """
    obstacles = [_footprint_of(item) for item in layout.furniture]
    out = []
    for i, fp in enumerate(layout.footprints()):
        area = abs(signed_area(fp))
        lo, hi = fp.min(axis=0), fp.max(axis=0)
        length = float(np.linalg.norm(hi - lo))
        need = max(area / per_room_area, length / per_room_length)
        count = int(np.clip(np.ceil(need), 1, max_per_room))
        cand = lo + rng.random((400, 2)) * (hi - lo)
        ok = points_in_polygon(cand, fp)
        ok &= distance_to_boundary(cand, fp) >= min(wall_clearance, _inradius(fp) * 0.5)
        for ob in obstacles:
            ok &= ~points_in_polygon(cand, ob)
        cand = cand[ok]
        if len(cand) == 0:
            continue
        chosen = _spread(cand, count, rng)
        for xy in chosen:
            ceiling = float(layout.ceiling_z(i, xy[None])[0])
            z = min(rng.uniform(*height), ceiling - 0.3)
            out.append([xy[0], xy[1], z])
    return np.asarray(out, dtype=np.float64).reshape(-1, 3)


def _inradius(fp: np.ndarray) -> float:
    lo, hi = fp.min(axis=0), fp.max(axis=0)
    grid = lo + (np.stack(np.meshgrid(np.linspace(0.05, 0.95, 15), np.linspace(0.05, 0.95, 15)),
                          -1).reshape(-1, 2)) * (hi - lo)
    grid = grid[points_in_polygon(grid, fp)]
    return float(distance_to_boundary(grid, fp).max()) if len(grid) else 0.0


def _spread(cand: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` well-spread, room-centred positions among the candidates (M, 2).

    Farthest-point start, then a few k-means steps (so tripods sit in the middle of their part
    of the room rather than in corners), each snapped to the nearest candidate.
    """
    chosen = [cand[rng.integers(len(cand))]]
    while len(chosen) < min(count, len(cand)):
        d = np.min(np.linalg.norm(cand[:, None] - np.asarray(chosen)[None], axis=-1), axis=1)
        chosen.append(cand[int(np.argmax(d))])
    centres = np.asarray(chosen, dtype=np.float64)
    for _ in range(10):
        owner = np.argmin(np.linalg.norm(cand[:, None] - centres[None], axis=-1), axis=1)
        for k in range(len(centres)):
            if np.any(owner == k):
                centres[k] = cand[owner == k].mean(axis=0)
    snap = np.argmin(np.linalg.norm(cand[:, None] - centres[None], axis=-1), axis=0)
    return cand[snap]


def _footprint_of(item) -> np.ndarray:
    sx, sy = item.size[0], item.size[1]
    a = np.deg2rad(item.yaw_deg)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    local = np.array([[-sx, -sy], [sx, -sy], [sx, sy], [-sx, sy]]) / 2.0 * 1.2
    return local @ rot.T + np.asarray(item.centre)


def simulate(layout: Layout, seed: int = 0, scanner: str | ScannerModel = 'raycast',
             n_points: int = 300_000, missing_scanners: float = 0.0,
             scanner_positions: np.ndarray | None = None,
             per_room_area: float = 30.0) -> SimulatedScan:
    """Scan ``layout`` and return the points with their ground-truth room ids.

    Parameters
    ----------
    layout : Layout
    seed : int
        Seed of ``numpy.random.default_rng``; the same seed gives the same cloud.
    scanner : 'raycast', 'surface' or ScannerModel
        Physical ray casting (occlusion, range-dependent density, noise) or uniform area
        sampling of the room surfaces.
    n_points : int
        Approximate number of points (1e5 .. 3e7).
    missing_scanners : float in [0, 1)
        Fraction of scanner positions dropped at random (at least one is kept), so some rooms
        are seen only through their doors.
    scanner_positions : (S, 3) ndarray [m], optional
        Explicit positions in the layout frame instead of the automatic ones.
    per_room_area : float [m2]
        One automatic scanner position per this much floor area (see :func:`place_scanners`).

    Returns
    -------
    SimulatedScan
    """
    model = scanner if isinstance(scanner, ScannerModel) else ScannerModel(kind=scanner)
    if not 0.0 <= missing_scanners < 1.0:
        raise ValueError(f'missing_scanners must be in [0, 1), got {missing_scanners}')
    if n_points < 1:
        raise ValueError(f'n_points must be >= 1, got {n_points}')
    rng = np.random.default_rng(seed)
    mesh = build_mesh(layout)
    if scanner_positions is None:
        positions = place_scanners(layout, rng, per_room_area=per_room_area)
    else:
        positions = np.asarray(scanner_positions, dtype=np.float64).reshape(-1, 3)
    if missing_scanners > 0 and len(positions) > 1:
        keep = rng.random(len(positions)) >= missing_scanners
        if not keep.any():
            keep[rng.integers(len(positions))] = True
        positions = positions[keep]
    if model.kind == 'raycast':
        pts, gt, which = raycast(mesh, positions, n_points, model, rng)
    else:
        pts, gt = sample_surface(mesh, n_points, model, rng, keep=mesh.owner >= 0)
        which = np.full(len(pts), -1, dtype=np.int32)
    rot = layout.rotation()
    pts[:, :2] = pts[:, :2] @ rot.T
    world_positions = positions.copy()
    world_positions[:, :2] = positions[:, :2] @ rot.T
    footprints = [layout.to_world(fp) for fp in layout.footprints()]
    return SimulatedScan(pts, gt, world_positions, which, footprints, layout, mesh)
