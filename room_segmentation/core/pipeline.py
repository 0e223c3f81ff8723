"""The whole method of Bobkov et al. (ICME 2017), Fig. 2 (a)-(f), stage by stage."""

from __future__ import annotations

from contextlib import contextmanager
from functools import partial
import os
import threading
import time
from typing import Callable, NamedTuple

import numpy as np

from . import (
    cell_graph,
    clearance,
    clustering,
    connections,
    directions,
    fragments,
    free_space,
    interior,
    labeling,
    noise,
    potential_field,
    storeys,
    visibility,
    voxel_grid,
    wall_lines,
)
from .heights import RoomHeights, room_heights, tall_rooms_warning
from .params import SegmentationParams
from .result import (
    BuildingSegmentation,
    MultiStoreyError,
    Room,
    Segmentation,
    SegmentationError,
    StageReport,
    VoxelGrid,
)
from .room_ids import renumbered


def _rss_bytes() -> int:
    try:
        with open('/proc/self/statm') as fh:
            return int(fh.read().split()[1]) * os.sysconf('SC_PAGE_SIZE')
    except (OSError, ValueError, IndexError):
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


class StageProfiler:
    """Wall time and peak resident memory of each stage (sampled every 10 ms)."""

    def __init__(self, progress: Callable[[str], None] | None = None):
        self.stages: list[StageReport] = []
        self._progress = progress

    @contextmanager
    def stage(self, name: str):
        peak = [_rss_bytes()]
        done = threading.Event()

        def sample():
            while not done.wait(0.01):
                peak[0] = max(peak[0], _rss_bytes())

        sampler = threading.Thread(target=sample, daemon=True)
        sampler.start()
        t0 = time.perf_counter()
        try:
            yield
        finally:
            seconds = time.perf_counter() - t0
            done.set()
            sampler.join()
            peak[0] = max(peak[0], _rss_bytes())
            self.stages.append(StageReport(name, seconds, peak[0]))
            if self._progress is not None:
                self._progress(f'{name}: {seconds:.2f} s, peak {peak[0] / 2**20:.0f} MiB')


def segment_rooms(points: np.ndarray, params: SegmentationParams | None = None,
                  progress: Callable[[str], None] | None = None) -> Segmentation:
    """Segment an indoor point cloud into rooms.

    Parameters
    ----------
    points : (N, 3) array_like [m]
        The cloud, z up. Non-finite rows are allowed and get label -1.
    params : SegmentationParams, optional
        Defaults to the paper's values.
    progress : callable, optional
        Called with one line per finished stage.

    Returns
    -------
    Segmentation

    Raises
    ------
    SegmentationError
        Empty, too small or all-NaN input, or no interior space / no room found.
    """
    params = params or SegmentationParams()
    prof = StageProfiler(progress)
    rng = np.random.default_rng(params.random_seed)
    s = params.voxel_size

    with prof.stage('voxelization'):
        pts, keep, grid, point_voxel, occupied = voxelize(points, params, progress)

    with prof.stage('vertical_morphology'):
        busy = busy_voxels(occupied, params, progress)

    with prof.stage('dominant_directions'):
        warnings: list[str] = []
        dom, up_share = directions.directions_and_up_share(
            pts, params, rng, warn=warnings.append,
            on_surface=partial(voxel_grid.occupied_at, grid, occupied))

    with prof.stage('interior'):
        busy = lay_floors(busy, dom[0], up_share, params, progress).busy
        evidence = interior.enclosure_evidence(
            busy, dom, (params.w_below, params.w_above, params.w_both_z, params.w_dom1,
                        params.w_dom2),
            hole_closing=int(round(params.hole_closing_radius / s)),
            hole_fill=int(params.hole_fill_area / s ** 2))
        interior_mask = interior.interior_min_cut(evidence, ~busy, params.mrf_smoothness)
        del evidence
        if not interior_mask.any():
            raise SegmentationError('no interior free space found: the cloud does not '
                                    'enclose any volume (is it a single scan of a facade?)')

    with prof.stage('potential_field'):
        if params.anisotropic:
            pf3d = potential_field.anisotropic_potential_field(busy, interior_mask, s)
        else:
            pf3d = potential_field.isotropic_potential_field(busy, interior_mask, s)
        pf_map = potential_field.pf_map_2d(pf3d)

    with prof.stage('visibility'):
        cells, top_z = visibility.top_free_voxels(interior_mask, busy)
        on_wall = visibility.wall_stacks(busy, interior_mask, s, params.wall_stack_height)
        if on_wall.any():
            floor = ~on_wall[cells[:, 0], cells[:, 1]]
            cells, top_z = cells[floor], top_z[floor]
        block = max(1, int(round(params.superpixel_size / s)))
        superpixel = visibility.superpixels(cells, block)
        cell_pf = pf_map[cells[:, 0], cells[:, 1]].astype(np.float64)
        vis = None
        if params.use_visibility and params.w_vis > 0:
            vis = _superpixel_visibility(busy, grid, cells, top_z, superpixel, cell_pf,
                                         params, rng)

    with prof.stage('clustering'):
        feat = cell_graph.CellFeatures(cells=cells, xy=grid.cell_centres_xy(cells), pf=cell_pf,
                                       superpixel=superpixel, visibility=vis, top_z=top_z,
                                       busy=busy)
        cell_labels = clustering.cluster_cells(feat, params)
        room_map = np.full(grid.shape[:2], -1, dtype=np.int32)
        room_map[cells[:, 0], cells[:, 1]] = cell_labels
        if not (cell_labels >= 0).any():
            raise SegmentationError('no room found')
        if params.clustering != 'paper':
            room_map = _split_along_walls(room_map, busy, dom, params)
            room_map = fragments.dissolve_junction_fragments(
                room_map, s, params.fragment_max_area, params.fragment_open_share)

    with prof.stage('labeling'):
        if params.roofed_reach > 0:
            roofed = labeling.roofed_columns(busy, s, params.roofed_min_headroom,
                                             params.roofed_neighbourhood)
            room_map = labeling.extend_under_roof(room_map, roofed, s, params.roofed_reach)
        stack_labels = np.broadcast_to(room_map[:, :, None], grid.shape)
        voxel_labels = np.where(occupied | interior_mask, stack_labels, -1).astype(np.int32)
        walls = occupied & (voxel_labels < 0)
        voxel_labels = labeling.label_busy_voxels(voxel_labels, walls, s,
                                                  params.busy_neighbours,
                                                  params.busy_max_distance)
        labels = np.full(len(keep), -1, dtype=np.int32)
        labels[keep] = labeling.label_points(voxel_labels, point_voxel)

    with prof.stage('room_facts'):
        heights = room_heights(pts[:, 2], point_voxel, busy, room_map, s, busy & ~occupied,
                               float(grid.origin[2]))
        rooms = _room_facts(pts, labels[keep], room_map, s, heights)
        line = tall_rooms_warning(np.array([r.height_m for r in rooms]),
                                  np.array([r.area_m2 for r in rooms]))
        if line is not None:
            warnings.append(line)
        free_height = connections.free_height_map(occupied | busy, s)

    return Segmentation(labels=labels, grid=grid, pf_map=pf_map, room_map=room_map,
                        rooms=rooms, dominant_directions=dom, interior_mask=interior_mask,
                        busy=busy, potential_field=pf3d, stages=prof.stages, params=params,
                        warnings=warnings, free_height_map=free_height)


def voxelize(points: np.ndarray, params: SegmentationParams,
             progress: Callable[[str], None] | None = None):
    """The voxelization stage of §3.1: finite points, main body, grid, occupancy, storey.

    Parameters
    ----------
    points : (N, 3) array_like [m]
        The cloud, z up.
    params : SegmentationParams
    progress : callable, optional

    Returns
    -------
    pts : (M, 3) float64 ndarray [m]
        The points kept (finite, in the main body, on the storey asked for).
    keep : (N,) bool ndarray
        Which input points they are.
    grid : VoxelGrid
    point_voxel : (M, 3) int ndarray
        Voxel index of each kept point.
    occupied : (nx, ny, nz) bool ndarray
        Voxels holding points (after the sparse-noise rule).

    Raises
    ------
    SegmentationError
        Empty, all-NaN, too small or flat input; a multi-storey cloud with ``storey`` -1
        (:class:`MultiStoreyError`); a ``storey`` the cloud does not hold.
    """
    s = params.voxel_size
    pts, keep = voxel_grid.finite_points(points)
    if len(pts) == 0:
        raise SegmentationError('the cloud has no finite points'
                                if len(keep) else 'the cloud is empty')
    body = voxel_grid.main_body(pts, params.outlier_gap, params.outlier_min_fraction)
    if not body.all():
        keep[keep] = body
        pts = pts[body]
        if progress is not None:
            progress(f'{int((~body).sum())} outlier points far from the main body are '
                     f'left unlabelled')
    if len(pts) < params.min_points:
        raise SegmentationError(f'the cloud has {len(pts)} finite points; at least '
                                f'min_points={params.min_points} are needed')
    grid = voxel_grid.make_grid(pts, s, params.max_voxels, params.grid_phase)
    if min(grid.shape) < 3:
        raise SegmentationError('the cloud is flat: it spans fewer than 3 voxels along '
                                'some axis, so no room volume can be enclosed')
    point_voxel = voxel_grid.voxel_indices(grid, pts)
    occupied = _occupancy(grid, pts, point_voxel, params, progress)
    found = storeys.find_storeys(pts, storey_occupancy(occupied, params),
                                 float(grid.origin[2]), s, params.storey_min_height,
                                 params.storey_min_share)
    if found.count > 1 or params.storey > 0:
        pts, keep, grid, point_voxel, occupied = _one_storey(pts, keep, found, params)
        if progress is not None:
            progress(f'storey {params.storey} of {found.count}: {len(pts)} points')
    return pts, keep, grid, point_voxel, occupied


def storey_occupancy(occupied: np.ndarray, params: SegmentationParams) -> np.ndarray:
    """``occupied`` with the floor of a cloud without its floor laid, for finding storeys.

    A storey is a room-high free run standing on a floor (:mod:`.storeys`). Where the ground
    floor's points were left out, the lowest storey's free space stands on nothing, so a
    cloud of two storeys would be found as one, and a room and the room above it would share
    an id. The floor that :func:`lay_floors` lays later, behind the same gate
    (``interior.lay_missing_floor``: most non-empty stacks lifted a wall height above the foot
    of their nearest wall), is laid here too; a cloud with its floor is left as it is.
    """
    if params.missing_floor_min_height <= 0:
        return occupied
    height, reach, _ = floor_step_voxels(params)
    return interior.lay_missing_floor(occupied, height, params.missing_floor_min_share,
                                      reach)[0]


def busy_voxels(occupied: np.ndarray, params: SegmentationParams,
                progress: Callable[[str], None] | None = None) -> np.ndarray:
    """The busy voxels of §3.1: vertical morphology, then the open wall tops carried up.

    Parameters
    ----------
    occupied : (nx, ny, nz) bool ndarray
    params : SegmentationParams
    progress : callable, optional

    Returns
    -------
    (nx, ny, nz) bool ndarray
    """
    busy = free_space.vertical_morphology(occupied, params.morphology_max_run)
    if params.open_wall_min_height > 0:
        busy, carried = free_space.extend_open_wall_tops(
            busy, max(1, int(round(params.open_wall_min_height / params.voxel_size))),
            params.open_wall_min_share,
            min_length=int(round(params.open_wall_min_length / params.voxel_size)))
        if carried and progress is not None:
            progress(f'{carried} wall stacks have open tops (a narrow-field scan): carried '
                     f'up to the top of the grid')
    return busy


def floor_step_voxels(params: SegmentationParams) -> tuple[int, int, int]:
    """(wall height, reach, wall gap) [voxels] of the floor steps (:func:`lay_floors`).

    ``missing_floor_min_height``, ``missing_floor_reach`` and ``interior.WALL_MAX_GAP`` in
    voxels, at least one each.
    """
    s = params.voxel_size
    return tuple(max(1, int(round(v / s))) for v in (
        params.missing_floor_min_height, params.missing_floor_reach, interior.WALL_MAX_GAP))


class FloorsLaid(NamedTuple):
    """The busy voxels after :func:`lay_floors`, and how many stacks each step laid."""

    busy: np.ndarray
    """(nx, ny, nz) bool ndarray; the busy voxels given when no floor is laid."""
    inside_walls: int
    """Stacks given a floor inside the walls (a cloud of walls alone)."""
    missing_floor: int
    """Stacks given a floor under them (a cloud without its floor)."""


def lay_floors(busy: np.ndarray, dom1: np.ndarray, up_share: float, params: SegmentationParams,
               progress: Callable[[str], None] | None = None) -> FloorsLaid:
    """The floor Eq. (1) of §3.1 needs where the cloud left it out (not in the paper).

    Two steps, each behind its own gate, then the vertical morphology again (a table top or
    shelf over a laid floor is no longer its stack's lowest run): a floor inside the walls of
    a cloud of walls alone (``interior.lay_floor_inside_walls``, only when ``up_share`` is
    under ``directions.UP_MIN_SHARE``), then a floor under the lifted stacks of a cloud
    without its floor (``interior.lay_missing_floor``). ``missing_floor_min_height`` = 0
    turns both off.

    Parameters
    ----------
    busy : (nx, ny, nz) bool ndarray
        Busy voxels after the vertical morphology and the open wall tops.
    dom1 : (3,) float
        First dominant direction.
    up_share : float
        Share of the normals facing up (``directions.directions_and_up_share``).
    params : SegmentationParams
    progress : callable, optional

    Returns
    -------
    FloorsLaid
        Its ``busy`` is ``busy`` itself when no floor is laid.
    """
    laid = {'inside_walls': 0, 'missing_floor': 0}
    if params.missing_floor_min_height <= 0:
        return FloorsLaid(busy, **laid)
    height, reach, max_gap = floor_step_voxels(params)
    steps = []
    if up_share < directions.UP_MIN_SHARE:
        steps.append(('inside_walls', lambda b: interior.lay_floor_inside_walls(
            b, height, dom1, params.walls_only_min_share, reach, max_gap=max_gap),
            'stacks inside the walls have no floor and most are empty (a cloud of walls '
            'alone): a floor is laid at the foot of the nearest wall'))
    steps.append(('missing_floor',
                  lambda b: interior.lay_missing_floor(b, height, params.missing_floor_min_share,
                                                       reach),
                  'stacks have no floor under them (a cloud without its floor): a floor is '
                  'laid at the foot of the nearest wall'))
    for name, lay, message in steps:
        busy, laid[name] = lay(busy)
        if laid[name]:
            busy = free_space.vertical_morphology(busy, params.morphology_max_run)
            if progress is not None:
                progress(f'{laid[name]} {message}')
    return FloorsLaid(busy, **laid)


class WholeCloud(NamedTuple):
    """A cloud's kept points, grid and occupancy, as :func:`voxelize` makes them."""

    points: np.ndarray
    """(M, 3) float64 ndarray [m]: the finite points of the main body."""
    grid: VoxelGrid
    occupied: np.ndarray
    """(nx, ny, nz) bool ndarray: voxels holding points, without the uniform noise."""


def whole_cloud_occupancy(points: np.ndarray, params: SegmentationParams) -> WholeCloud:
    """:func:`voxelize` of the whole cloud: no storey is cut out and no size is checked.

    Parameters
    ----------
    points : (N, 3) array_like [m]
        The cloud, z up.
    params : SegmentationParams

    Raises
    ------
    SegmentationError
        No finite point, or a grid over ``max_voxels``.
    """
    pts, _ = voxel_grid.finite_points(points)
    if len(pts) == 0:
        raise SegmentationError('the cloud has no finite points')
    pts = pts[voxel_grid.main_body(pts, params.outlier_gap, params.outlier_min_fraction)]
    grid = voxel_grid.make_grid(pts, params.voxel_size, params.max_voxels, params.grid_phase)
    occupied = _occupancy(grid, pts, voxel_grid.voxel_indices(grid, pts), params, None)
    return WholeCloud(pts, grid, occupied)


def check_up_axis(points: np.ndarray, params: SegmentationParams) -> str | None:
    """``directions.up_axis_warning`` of a whole cloud, for a cloud refused before §3.1 runs.

    A cloud on its side is often refused by the storey check (its walls at the two ends of
    the z range look like two floors) before the normals of §3.1 are estimated, so the
    refusal alone would not say why. This estimates them as §3.1 does and reads the same
    normals as the pipeline's warning (``directions.directions_and_up_share``): those of the
    main body on sampled surfaces, in busy voxels of :func:`whole_cloud_occupancy`. Every
    normal is read when that grid cannot be made (over ``max_voxels``).

    Parameters
    ----------
    points : (N, 3) float ndarray [m]
    params : SegmentationParams

    Returns
    -------
    str or None
        The warning line, or None (also for a cloud without finite points).
    """
    try:
        cloud = whole_cloud_occupancy(points, params)
        pts, on_surface = cloud.points, partial(voxel_grid.occupied_at, cloud.grid,
                                                cloud.occupied)
    except SegmentationError:
        pts, on_surface = voxel_grid.finite_points(points)[0], None
    if len(pts) == 0:
        return None
    found = directions.cloud_normals(pts, params, on_surface)
    return directions.up_axis_warning(found.surface, found.where)


def segment_storeys(points: np.ndarray, params: SegmentationParams | None = None,
                    progress: Callable[[str], None] | None = None) -> BuildingSegmentation:
    """Segment every storey of a cloud, each alone, with room ids unique across the storeys.

    §3.1 encloses one storey: fed two, the free space of the slab between them joins them
    (docs/method.md, "Storeys"). So each storey found by :func:`.storeys.find_storeys` is
    cut out and segmented as :func:`segment_rooms` does with ``storey`` = k, and storey k's
    room ids are shifted past those of the storeys below it.

    Parameters
    ----------
    points : (N, 3) array_like [m]
        The cloud, z up.
    params : SegmentationParams, optional
        ``storey`` must be -1 (every storey); ``storey`` = K gives storey K alone.
    progress : callable, optional
        Called with one line per finished stage and storey.

    Returns
    -------
    BuildingSegmentation
        One result per storey; a single-storey cloud gives one result, the same as
        :func:`segment_rooms`.

    Raises
    ------
    SegmentationError
        The cloud as a whole cannot be segmented (empty, all-NaN, too small), or no storey
        gave a result (the message names each storey's reason).
    """
    params = params or SegmentationParams()
    try:        # storey = K, or a single storey, is one run; several storeys raise
        return BuildingSegmentation([segment_rooms(points, params, progress)])
    except MultiStoreyError as exc:
        levels = exc.storeys
    results: list[Segmentation | None] = []
    errors: dict[int, str] = {}
    offset = 0
    for k in range(levels.count):
        if progress is not None:
            progress(f'storey {k} of {levels.count} (floor at z = {levels.floors[k]:.2f} m)')
        try:
            seg = segment_rooms(points, params.replace(storey=k), progress)
        except SegmentationError as exc:
            errors[k] = str(exc)
            results.append(None)
            if progress is not None:
                progress(f'storey {k}: not segmented: {exc}')
            continue
        results.append(_renumbered(seg, offset))
        offset += max((r.room_id for r in seg.rooms), default=-1) + 1
    if not any(seg is not None for seg in results):
        reasons = '; '.join(f'storey {k}: {m}' for k, m in errors.items())
        raise SegmentationError(f'no storey of the {levels.count} could be segmented '
                                f'({reasons})')
    return BuildingSegmentation(results, levels, errors)


def _renumbered(seg: Segmentation, offset: int) -> Segmentation:
    """``seg`` with every room id shifted by ``offset`` (labels, room map, rooms)."""
    if offset == 0:
        return seg
    return renumbered(seg, {r.room_id: r.room_id + offset for r in seg.rooms})


def _split_along_walls(room_map, busy, dom, params):
    """Rooms split at their clearance saddles, then along the wall chains of dom1 and dom2.

    Both steps (core/clearance.py, core/wall_lines.py) read the same wall stacks; with
    ``wall_line_min_length`` 0 there are none, and the clearance is to the outside floor only.
    """
    s = params.voxel_size
    with_lines = params.wall_line_min_length > 0
    walls = (wall_lines.wall_columns(busy, s, params.wall_line_min_length) if with_lines
             else np.zeros(room_map.shape, dtype=bool))
    room_map = clearance.split_at_clearance_saddles(
        room_map, walls, s, params.clearance_saddle_ratio, params.pf_cap,
        params.min_persistence, params.hole_fill_area)
    if not with_lines:
        return room_map
    walls &= room_map < 0
    chains = wall_lines.wall_chains(walls, dom, s, params.wall_line_min_length,
                                    params.wall_line_max_gap)
    return wall_lines.split_along_wall_lines(
        room_map, walls, chains, s, params.wall_line_share, params.wall_line_min_length,
        params.passage_width / 2.0, params.wall_max_thickness, params.remote_min_area)


def _one_storey(pts, keep, found, params):
    """Crop the cloud to storey ``params.storey`` of ``found`` and voxelize it again.

    The storey's stray clusters are dropped as the whole cloud's are
    (:func:`.voxel_grid.main_body`).
    """
    floors = ', '.join(f'{z:.2f}' for z in found.floors)
    if params.storey < 0:
        raise MultiStoreyError(
            f'the cloud holds {found.count} storeys (floors at z = {floors} m) and is '
            f'segmented one storey at a time: set storey to 0..{found.count - 1} '
            f'(CLI: --storey K; without it the CLI segments every storey)', found)
    if params.storey >= found.count:
        raise SegmentationError(
            f'storey={params.storey} was asked for, but the cloud holds {found.count} '
            f'storey(s) (floors at z = {floors} m)')
    inside = found.index_of(pts[:, 2]) == params.storey
    # stray clusters are judged within the storey: another storey next to them (a scan seen
    # through a window lies beside the floor above) must not keep them in
    inside[inside] = voxel_grid.main_body(pts[inside], params.outlier_gap,
                                          params.outlier_min_fraction)
    keep = keep.copy()
    keep[keep] = inside
    pts = pts[inside]
    if len(pts) < params.min_points:
        raise SegmentationError(f'storey {params.storey} has {len(pts)} points; at least '
                                f'min_points={params.min_points} are needed')
    grid = voxel_grid.make_grid(pts, params.voxel_size, params.max_voxels,
                                 params.grid_phase)
    point_voxel = voxel_grid.voxel_indices(grid, pts)
    return pts, keep, grid, point_voxel, _occupancy(grid, pts, point_voxel, params, None)


def _occupancy(grid, pts, point_voxel, params, progress):
    """Busy voxels of §3.1, without the points of uniform noise (core/noise.py)."""
    if params.noise_lone_share <= 0:
        return voxel_grid.occupancy(grid, point_voxel)
    counts = noise.cell_counts(grid.shape, point_voxel)
    noisy, cell = noise.noise_points(pts, grid.origin, grid.voxel_size, grid.shape, point_voxel,
                                     params.noise_lone_share, params.noise_min_density, counts)
    if not noisy.any():
        return counts > 0                         # the occupancy, from the same count
    if progress is not None:
        progress(f'uniform noise: {int(noisy.sum())} points in sparse cells of {cell:.2f} m in '
                 f'mid-air are left out of the occupancy')
    return voxel_grid.occupancy(grid, point_voxel[~noisy])


def _superpixel_visibility(busy, grid, cells, top_z, superpixel, cell_pf, params, rng):
    """Visibility vectors (S, T) of the superpixels' representatives against sampled targets.

    The representative of a superpixel is the top free voxel of its highest-PF cell (the top
    free voxel is the paper's choice, §3.2); targets are representatives chosen by
    farthest-point sampling.
    """
    n_sp = int(superpixel.max()) + 1
    order = np.lexsort((-cell_pf, superpixel))
    first = np.ones(len(order), dtype=bool)
    first[1:] = superpixel[order][1:] != superpixel[order][:-1]
    rep = order[first]                      # one cell per superpixel, by superpixel id
    rep_vox = np.column_stack([cells[rep], top_z[rep]])
    rep_xy = grid.cell_centres_xy(cells[rep])
    targets = visibility.farthest_point_targets(rep_xy, params.visibility_targets, rng)
    vis = visibility.visibility_vectors(busy, grid.voxel_size, rep_vox,
                                        rep_vox[targets], params.visibility_range)
    assert vis.shape == (n_sp, len(targets))
    return vis


def _room_facts(points: np.ndarray, labels: np.ndarray, room_map: np.ndarray,
                voxel_size: float, heights: RoomHeights) -> list[Room]:
    """Per-room point count, floor area, centroid, bounds, floor height, clear height, volume.

    Unbuffered per-label reductions (``ufunc.at``), three passes per axis over the points, not
    one pass over all points per room (a 3e7-point floor has dozens of rooms).
    """
    ids = np.unique(room_map[room_map >= 0])
    n_ids = int(ids.max()) + 1 if len(ids) else 0
    area = np.bincount(room_map[room_map >= 0], minlength=n_ids)
    slot = labels.astype(np.intp) + 1            # slot 0 gathers the unlabelled points
    count = np.bincount(slot, minlength=n_ids + 1)[1:n_ids + 1]
    total = np.zeros((n_ids + 1, 3))
    low = np.full((n_ids + 1, 3), np.inf)
    high = np.full((n_ids + 1, 3), -np.inf)
    for axis in range(3):
        column = points[:, axis]
        np.add.at(total[:, axis], slot, column)
        np.minimum.at(low[:, axis], slot, column)
        np.maximum.at(high[:, axis], slot, column)
    rooms = []
    for rid in ids:
        n = int(count[rid])
        if n:
            centroid, lo, hi = total[rid + 1] / n, low[rid + 1], high[rid + 1]
        else:
            centroid = lo = hi = np.full(3, np.nan)
        rooms.append(Room(room_id=int(rid), point_count=n,
                          area_m2=float(area[rid]) * voxel_size ** 2, centroid=centroid,
                          bbox_min=lo, bbox_max=hi, height_m=float(heights.height_m[rid]),
                          volume_m3=float(heights.volume_m3[rid]),
                          floor_z=float(heights.floor_z[rid])))
    return rooms
