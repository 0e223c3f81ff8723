"""Real 2D building maps with room ground truth, extruded to a 3D scan (issue 3, part 2).

A map image (free / occupied / unknown pixels, 0.05 m each) becomes a building: occupied pixels
become walls up to the ceiling, small occupied blobs and blobs detached from the main wall
structure become low furniture, floor and ceiling cover the free space (unknown pixels get
nothing).  The mesh is then scanned by the same ray-casting scanner as the synthetic buildings,
from tripods placed inside the ground-truth rooms.  The ground-truth image gives a room id per
2D cell, carried to every scanned point.

Raster convention (as everywhere in the package): ``raster[i, j]`` is the cell with x index i
and y index j, x to the right and y up, so image pixel (row r, column c) is cell
(c, height - 1 - r); cell (i, j) covers x in [i * res, (i + 1) * res).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .geometry import MeshBuilder, TriangleMesh
from .scanner import ScannerModel, raycast

RESOLUTION = 0.05
"""Metres per pixel of the ipa and ROSE2 maps."""

MAP_FORMATS = ('ipa', 'rose2')


@dataclass(frozen=True)
class ExtrusionParams:
    """How a 2D map is turned into 3D.

    Attributes
    ----------
    ceiling_height : float [m]
    furniture_height : float [m]
        Height of occupied blobs classed as furniture.
    min_wall_area : float [m2]
        Occupied blobs smaller than this are never part of the main wall structure.
    min_wall_length : float [m]
        Blobs detached from the main wall structure are walls only when their bounding-box
        diagonal reaches this; otherwise furniture.
    main_structure_fraction : float
        Blobs of at least this fraction of the largest blob's area form the main wall
        structure (with the ground truth, only those that bound a room: see
        :func:`classify_occupied`).
    wall_band : float [m]
        ipa maps only: non-free pixels within this distance of free space are walls, the rest
        is unknown (their walls are drawn in a grey close to the background grey).
    floor_under_unknown_rooms : bool
        Unknown pixels inside a ground-truth room (floor the 2D laser did not see behind
        clutter, which a 3D scanner would see) get floor and ceiling too; no wall is added, so
        room boundaries still come from the map only.
    boundary_wall_band : float [m]
        Occupied pixels within this distance of a ground-truth room boundary (between two
        rooms, or a room and no room) are walls whatever their blob: a 2D SLAM map draws a
        glass wall, or a wall the laser saw at a grazing angle, as a dotted line, which would
        otherwise become low furniture. Only pixels the map marks occupied are promoted; no
        wall is added. 0 = off.
    lintel_gap : float [m]
        Gaps narrower than this between wall pixels are doorways: a 2D map shows them as free
        space, but a building has a wall above every door. They get a lintel from
        ``lintel_height`` up to the ceiling. 0 = no lintels (full-height openings).
    lintel_height : float [m]
        Underside of the lintels (the door height).
    points_per_m2 : float [1/m2]
        Scan density: points per square metre of free floor.
    area_per_scanner : float [m2]
        One tripod per this much room floor ...
    length_per_scanner : float [m]
        ... or per this much of the room's diagonal, whichever asks for more (1..6 per room).
    scanner_height : float [m]
        Height of the scanner above the floor (a tripod; a robot's lidar is lower).
    """

    ceiling_height: float = 2.6
    furniture_height: float = 0.8
    min_wall_area: float = 0.5
    min_wall_length: float = 4.0
    main_structure_fraction: float = 0.1
    wall_band: float = 0.3
    floor_under_unknown_rooms: bool = True
    boundary_wall_band: float = 0.2
    lintel_gap: float = 1.2
    lintel_height: float = 2.1
    points_per_m2: float = 1200.0
    area_per_scanner: float = 40.0
    length_per_scanner: float = 12.0
    scanner_height: float = 1.5


@dataclass
class MapScan:
    """A map extruded to 3D and scanned.

    Attributes
    ----------
    points : (N, 3) float64 [m]
    gt_labels : (N,) int32
        Ground-truth room per point, -1 = none.
    gt_raster : (nx, ny) int32
        Ground-truth room per 2D cell, -1 = none.
    free : (nx, ny) bool
        Free cells of the map.
    origin : (2,) float64 [m]
        Corner of cell (0, 0) (always 0, 0).
    resolution : float [m]
    scanner_positions : (S, 3) float64 [m]
    mesh : TriangleMesh
    """

    points: np.ndarray
    gt_labels: np.ndarray
    gt_raster: np.ndarray
    free: np.ndarray
    origin: np.ndarray
    resolution: float
    scanner_positions: np.ndarray
    mesh: TriangleMesh

    @property
    def n_rooms(self) -> int:
        return int(len(np.unique(self.gt_raster[self.gt_raster >= 0])))


# ------------------------------------------------------------------------------------------
# Reading maps and ground truth
# ------------------------------------------------------------------------------------------
def _read_grey(path: str | Path) -> np.ndarray:
    from PIL import Image

    try:
        with Image.open(path) as im:
            return np.asarray(im.convert('L'), dtype=np.uint8)
    except (OSError, ValueError) as exc:
        raise ValueError(f'cannot read map image {path}: {exc}') from None


def _to_cells(image: np.ndarray) -> np.ndarray:
    """Image (rows, cols) -> raster (nx, ny) with x right and y up."""
    return np.ascontiguousarray(image[::-1].T)


def read_occupancy(path: str | Path, fmt: str,
                   params: ExtrusionParams = ExtrusionParams()) -> tuple[np.ndarray, np.ndarray]:
    """Free and occupied masks (nx, ny) bool of a map image; the rest is unknown.

    'rose2': free >= 250; occupied = darker than the unknown grey (the most common non-free
    value: 153 or 205) by more than 10 grey levels, and at least every pixel < 100 (the maps
    are blurred, anti-aliased SLAM maps).
    'ipa': free > 250; walls are the non-free pixels within ``params.wall_band`` of free space.
    """
    from scipy import ndimage

    grey = _to_cells(_read_grey(path))
    if fmt == 'rose2':
        free = grey >= 250
        unknown_grey = int(np.argmax(np.bincount(grey[~free].ravel(), minlength=256)))
        return free, grey < max(100, unknown_grey - 10)
    if fmt == 'ipa':
        free = grey > 250
        band = ndimage.distance_transform_edt(~free) * RESOLUTION <= params.wall_band
        return free, band & ~free
    raise ValueError(f'map format must be one of {MAP_FORMATS}, got {fmt!r}')


def read_ground_truth(path: str | Path, fmt: str, shape: tuple[int, int] | None = None,
                      free: np.ndarray | None = None) -> np.ndarray:
    """Ground-truth room id per cell (nx, ny) int32, -1 = no room.

    'ipa': white (> 250) regions separated by black lines, 8-connected flood fill, regions
    under 100 px ignored.  'rose2': one room per colour, black = none, colours under 200 px
    ignored.  With ``shape`` (the map's), a +-1 px size difference is fixed by the shift that
    puts most room cells on free map cells.
    """
    from PIL import Image
    from scipy import ndimage

    try:
        with Image.open(path) as im:
            rgb = np.asarray(im.convert('RGB'), dtype=np.uint8)
    except (OSError, ValueError) as exc:
        raise ValueError(f'cannot read ground-truth image {path}: {exc}') from None
    if fmt == 'ipa':
        white = rgb.min(axis=2) > 250
        lab, n = ndimage.label(white, structure=np.ones((3, 3), dtype=bool))
        counts = np.bincount(lab.ravel(), minlength=n + 1)
        keep = np.flatnonzero(counts >= 100)
        keep = keep[keep > 0]
        lut = np.full(n + 1, -1, dtype=np.int32)
        lut[keep] = np.arange(len(keep), dtype=np.int32)
        rooms = lut[lab]
    elif fmt == 'rose2':
        key = (rgb[..., 0].astype(np.int64) << 16) | (rgb[..., 1].astype(np.int64) << 8) | \
            rgb[..., 2]
        black = rgb.max(axis=2) < 20
        ids, inv, counts = np.unique(key.ravel(), return_inverse=True, return_counts=True)
        valid = (counts >= 200) & ~np.isin(ids, np.unique(key[black]))
        lut = np.full(len(ids), -1, dtype=np.int32)
        lut[valid] = np.arange(valid.sum(), dtype=np.int32)
        rooms = lut[inv].reshape(key.shape)
    else:
        raise ValueError(f'map format must be one of {MAP_FORMATS}, got {fmt!r}')
    raster = _to_cells(rooms)
    if shape is not None and raster.shape != tuple(shape):
        raster = _align(raster, tuple(shape), free)
    return raster


def _align(raster: np.ndarray, shape: tuple[int, int], free: np.ndarray | None) -> np.ndarray:
    """Fit ``raster`` into ``shape`` (sizes within +-2 px) at the best of the small shifts."""
    if any(abs(a - b) > 2 for a, b in zip(raster.shape, shape)):
        raise ValueError(f'ground truth {raster.shape} and map {shape} differ by more than 2 px')
    best, best_score = None, -1
    for di in range(-2, 3):
        for dj in range(-2, 3):
            out = np.full(shape, -1, dtype=np.int32)
            src_i0, dst_i0 = max(0, -di), max(0, di)
            src_j0, dst_j0 = max(0, -dj), max(0, dj)
            ni = min(raster.shape[0] - src_i0, shape[0] - dst_i0)
            nj = min(raster.shape[1] - src_j0, shape[1] - dst_j0)
            if ni <= 0 or nj <= 0:
                continue
            out[dst_i0:dst_i0 + ni, dst_j0:dst_j0 + nj] = \
                raster[src_i0:src_i0 + ni, src_j0:src_j0 + nj]
            score = int(((out >= 0) & free).sum()) if free is not None else -abs(di) - abs(dj)
            if score > best_score:
                best, best_score = out, score
    return best


# ------------------------------------------------------------------------------------------
# Mesh
# ------------------------------------------------------------------------------------------
def classify_occupied(occupied: np.ndarray, params: ExtrusionParams = ExtrusionParams(),
                      gt: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Split occupied cells (nx, ny) bool into walls and low furniture.

    Blobs are 8-connected after closing gaps of up to 0.2 m.  The *main wall structure* is every
    blob of at least ``main_structure_fraction`` of the largest blob's area (and at least
    ``min_wall_area``); those are walls.  A blob detached from it is a wall only when its
    bounding box is at least ``min_wall_length`` long (a broken or free-standing wall);
    everything else (desk rows, cupboards, bins, pillars) is low furniture.

    With the ground truth ``gt`` (nx, ny) int, a blob belongs to the main wall structure only
    if it also bounds a room: some of its cells lie within ``boundary_wall_band`` of a room
    boundary (:func:`room_boundary_band`). A SLAM map's walls break into many blobs, so the
    largest is small and the area rule alone would raise every desk row of an open-plan hall
    to the ceiling; a blob inside one room, away from its boundary, is furniture however large
    (unless it is ``min_wall_length`` long). Occupied cells within that band are walls whatever
    their blob (see :class:`ExtrusionParams`).
    """
    from scipy import ndimage

    grown = ndimage.binary_dilation(occupied, iterations=2)
    lab, n = ndimage.label(grown, structure=np.ones((3, 3), dtype=bool))
    area = np.bincount(lab[occupied], minlength=n + 1) * RESOLUTION ** 2
    area[0] = 0.0
    length = np.zeros(n + 1)
    for k, sl in enumerate(ndimage.find_objects(lab), start=1):
        if sl is not None:
            length[k] = np.hypot(sl[0].stop - sl[0].start, sl[1].stop - sl[1].start) * RESOLUTION
    main = (area >= params.main_structure_fraction * area.max()) & \
        (area >= params.min_wall_area)
    band = None
    if gt is not None and params.boundary_wall_band > 0:
        band = occupied & room_boundary_band(gt, params.boundary_wall_band)
        bounds_room = np.zeros(n + 1, dtype=bool)
        bounds_room[lab[band]] = True
        main &= bounds_room
    is_wall = main | (length >= params.min_wall_length)
    is_wall[0] = False
    walls = occupied & is_wall[lab]
    if band is not None:
        walls |= band
    return walls, occupied & ~walls


def room_boundary_band(gt: np.ndarray, band: float) -> np.ndarray:
    """Cells (nx, ny) bool within ``band`` [m] of a boundary of the ground truth ``gt``.

    A boundary separates two different rooms, or a room from the outside: the cells of no
    room (-1) connected to the border of the image. Unlabelled holes inside a room (furniture
    the annotator left out) are not boundaries.
    """
    from scipy import ndimage

    r = max(1, int(round(band / RESOLUTION)))
    size = 2 * r + 1
    none, _ = ndimage.label(gt < 0)
    edge = np.unique(np.concatenate([none[0], none[-1], none[:, 0], none[:, -1]]))
    outside = np.isin(none, edge[edge > 0])
    big = np.iinfo(np.int32).max
    hi = ndimage.maximum_filter(np.where(gt >= 0, gt, -1), size=size)
    lo = ndimage.minimum_filter(np.where(gt >= 0, gt, big), size=size)
    two_rooms = (hi >= 0) & (lo < hi)
    near_outside = ndimage.maximum_filter(outside, size=size)
    return two_rooms | ((hi >= 0) & near_outside)


def rectangles(mask: np.ndarray) -> np.ndarray:
    """Cover ``mask`` (nx, ny) bool by disjoint axis-aligned rectangles.

    Runs of cells along y are merged with identical runs in the next x column.

    Returns
    -------
    (R, 4) int64
        ``i0, j0, i1, j1`` with cells i0 <= i < i1, j0 <= j < j1.
    """
    mask = np.asarray(mask, dtype=bool)
    open_runs: dict[tuple[int, int], int] = {}
    out: list[list[int]] = []
    for i in range(mask.shape[0] + 1):
        col = mask[i] if i < mask.shape[0] else np.zeros(mask.shape[1], dtype=bool)
        padded = np.concatenate([[False], col, [False]])
        edges = np.flatnonzero(padded[1:] != padded[:-1])
        runs = set(zip(edges[0::2].tolist(), edges[1::2].tolist()))
        for run in list(open_runs):
            if run not in runs:
                out.append([open_runs.pop(run), run[0], i, run[1]])
        for run in runs:
            open_runs.setdefault(run, i)
    return np.asarray(out, dtype=np.int64).reshape(-1, 4)


def doorway_lintels(walls: np.ndarray, gap: float, chunk: int = 200_000) -> np.ndarray:
    """Cells of the openings narrower than ``gap`` [m] between wall cells: the doorways.

    A cell lies in a doorway when a wall stands on the far side of it, less than ``gap`` from
    its nearest wall: from each non-wall cell the line pointing away from the nearest wall
    cell is followed for ``gap`` minus that distance. This holds for walls in any direction.
    The cells found are widened by 0.1 m to cover the thickness of the wall.

    Parameters
    ----------
    walls : (nx, ny) bool
    gap : float [m]
        0 returns no cells.
    chunk : int
        Cells tested at a time (bounds the memory).

    Returns
    -------
    (nx, ny) bool
    """
    from scipy import ndimage

    limit = gap / RESOLUTION
    out = np.zeros_like(walls)
    if limit <= 0 or not walls.any():
        return out
    dist, (ni, nj) = ndimage.distance_transform_edt(~walls, return_indices=True)
    ci, cj = np.nonzero((dist > 0) & (dist < limit / 2.0 + 1.0))
    steps = np.arange(1.0, limit + 1.0, 0.5)
    for k in range(0, len(ci), chunk):
        i, j = ci[k:k + chunk], cj[k:k + chunk]
        d = dist[i, j]
        u = np.stack([i - ni[i, j], j - nj[i, j]], axis=1) / d[:, None]
        t = steps[None, :]
        si = np.rint(i[:, None] + u[:, 0, None] * t).astype(np.int64)
        sj = np.rint(j[:, None] + u[:, 1, None] * t).astype(np.int64)
        inside = (si >= 0) & (si < walls.shape[0]) & (sj >= 0) & (sj < walls.shape[1])
        hit = np.zeros(si.shape, dtype=bool)
        hit[inside] = walls[si[inside], sj[inside]]
        hit &= (d[:, None] + t) <= limit
        door = hit.any(axis=1)
        out[i[door], j[door]] = True
    # the cells found run along the opening; widen them to the wall's thickness
    return ndimage.binary_dilation(out, iterations=2) & ~walls & (dist < limit / 2.0 + 1.0)


def extrusion_mesh(free: np.ndarray, walls: np.ndarray, furniture: np.ndarray,
                   params: ExtrusionParams = ExtrusionParams(),
                   extra_floor: np.ndarray | None = None) -> TriangleMesh:
    """Walls, furniture, floor and ceiling as boxes and quads (owner -1: ground truth is 2D).

    Floor and ceiling cover ``free | furniture | extra_floor`` (all (nx, ny) bool).
    """
    mb = MeshBuilder()
    r = RESOLUTION
    h = params.ceiling_height
    lintels = doorway_lintels(walls, params.lintel_gap)
    for mask, z0, z1 in ((walls, 0.0, h), (furniture, 0.0, params.furniture_height),
                         (lintels, params.lintel_height, h)):
        for i0, j0, i1, j1 in rectangles(mask):
            mb.add_box(((i0 + i1) * r / 2, (j0 + j1) * r / 2), ((i1 - i0) * r, (j1 - j0) * r,
                       z1 - z0), z0, 0.0, -1)
    floor = free | furniture
    if extra_floor is not None:
        floor = floor | (extra_floor & ~walls)
    for i0, j0, i1, j1 in rectangles(floor):
        x0, y0, x1, y1 = i0 * r, j0 * r, i1 * r, j1 * r
        for z in (0.0, h):
            mb.add_quad(np.array([[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]]), -1)
    return mb.build()


def place_map_scanners(gt: np.ndarray, free: np.ndarray, params: ExtrusionParams,
                       rng: np.random.Generator, height: float = 1.5) -> np.ndarray:
    """Tripods (S, 3) [m]: in each ground-truth room, the free cells farthest from obstacles.

    One tripod per ``area_per_scanner`` of room floor or ``length_per_scanner`` of its diagonal
    (whichever asks for more), 1 to 6 per room, spread apart.
    """
    from scipy import ndimage

    clearance = ndimage.distance_transform_edt(free) * RESOLUTION
    out = []
    for room in np.unique(gt[gt >= 0]):
        cells = np.argwhere((gt == room) & free)
        if len(cells) == 0:
            continue
        area = len(cells) * RESOLUTION ** 2
        length = float(np.linalg.norm(cells.max(axis=0) - cells.min(axis=0))) * RESOLUTION
        need = max(area / params.area_per_scanner, length / params.length_per_scanner)
        count = int(np.clip(np.ceil(need), 1, 6))
        c = clearance[cells[:, 0], cells[:, 1]]
        good = cells[c >= min(0.5, 0.6 * c.max())]
        chosen = [cells[int(np.argmax(c))]]
        while len(chosen) < count and len(good) > 1:
            d = np.min(np.linalg.norm(good[:, None, :] - np.asarray(chosen)[None], axis=-1),
                       axis=1)
            if d.max() * RESOLUTION < 2.0:
                break
            chosen.append(good[int(np.argmax(d))])
        for ij in chosen:
            jitter = rng.uniform(-0.2, 0.2, 2) * RESOLUTION
            out.append([(ij[0] + 0.5) * RESOLUTION + jitter[0],
                        (ij[1] + 0.5) * RESOLUTION + jitter[1], height])
    return np.asarray(out, dtype=np.float64).reshape(-1, 3)


def point_ground_truth(points: np.ndarray, origins: np.ndarray, gt: np.ndarray,
                       step_back: float = 0.1, snap: float = 0.3) -> np.ndarray:
    """Room id (N,) of each scanned point from the 2D ground truth.

    A point is moved ``step_back`` [m] back along its ray (towards its scanner ``origins`` :
    (N, 3)), so a wall point takes the room it faces; a point that then still falls on a cell
    of no room takes the nearest room cell within ``snap`` [m], else -1.
    """
    from scipy import ndimage

    ray = points - origins
    norm = np.maximum(np.linalg.norm(ray, axis=1, keepdims=True), 1e-9)
    back = points - step_back * ray / norm
    ij = np.floor(back[:, :2] / RESOLUTION).astype(np.int64)
    ij[:, 0] = np.clip(ij[:, 0], 0, gt.shape[0] - 1)
    ij[:, 1] = np.clip(ij[:, 1], 0, gt.shape[1] - 1)
    dist, (ni, nj) = ndimage.distance_transform_edt(gt < 0, return_indices=True)
    snapped = np.where(dist * RESOLUTION <= snap, gt[ni, nj], -1).astype(np.int32)
    return snapped[ij[:, 0], ij[:, 1]]


def extrude_map(map_path: str | Path, gt_path: str | Path, fmt: str, seed: int = 0,
                params: ExtrusionParams | None = None, scanner: ScannerModel | None = None,
                missing_scanners: float = 0.0, n_points: int | None = None) -> MapScan:
    """Turn a 2D map and its ground-truth image into a scanned 3D building.

    Parameters
    ----------
    map_path, gt_path : path
        The occupancy map and its ground-truth image (see ../shared/data/README.md).
    fmt : 'ipa' or 'rose2'
        Pixel conventions of the dataset.
    seed : int
        Seed of the scan (tripod jitter, dropped tripods, ray phase, range noise).
    params : ExtrusionParams, optional
    scanner : ScannerModel, optional
    missing_scanners : float in [0, 1)
        Fraction of tripods dropped at random.
    n_points : int, optional
        Number of points; default ``params.points_per_m2`` times the free floor area.

    Returns
    -------
    MapScan
    """
    if fmt not in MAP_FORMATS:
        raise ValueError(f'map format must be one of {MAP_FORMATS}, got {fmt!r}')
    params = ExtrusionParams() if params is None else params
    scanner = ScannerModel() if scanner is None else scanner
    rng = np.random.default_rng(seed)
    free, occupied = read_occupancy(map_path, fmt, params)
    gt = read_ground_truth(gt_path, fmt, shape=free.shape, free=free)
    walls, furniture = classify_occupied(occupied, params, gt)
    unknown_room = (gt >= 0) & ~free & ~occupied if params.floor_under_unknown_rooms else None
    mesh = extrusion_mesh(free, walls, furniture, params, extra_floor=unknown_room)
    positions = place_map_scanners(gt, free, params, rng, height=params.scanner_height)
    if len(positions) == 0:
        raise ValueError(f'{gt_path}: no ground-truth room overlaps the free space of the map')
    if missing_scanners > 0 and len(positions) > 1:
        keep = rng.random(len(positions)) >= missing_scanners
        keep[rng.integers(len(positions))] = True
        positions = positions[keep]
    if n_points is None:
        n_points = int(params.points_per_m2 * free.sum() * RESOLUTION ** 2)
    pts, _, which = raycast(mesh, positions, n_points, scanner, rng)
    labels = point_ground_truth(pts, positions[which], gt)
    return MapScan(pts, labels, gt, free, np.zeros(2), RESOLUTION, positions, mesh)
