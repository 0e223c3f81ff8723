"""The benchmark suites: named cases that each yield a scan with floor-area ground truth.

* ``synthetic``: 24 seeded simulated buildings (13 non-Manhattan: slanted or curved walls or
  sloped ceilings; 6 heavily cluttered; 3 with missing tripods; 14 turned by a non-axis yaw),
  ray-cast with :mod:`room_segmentation.simulation`.
* ``ipa``: the 20 ipa_room_segmentation floor plans, plain and furnished (40 cases).
* ``ipa_trashbins``: the same plans with trash bins drawn in, plain and furnished (38 cases;
  two are left out, :data:`IPA_VARIANTS_LEFT_OUT`), scored against the same ground truth and
  scanned with the same seeds as ``ipa``: figures on maps the parameters were never looked at
  on.
* ``rose2``: the 4 ROSE2 laser-SLAM maps.
* ``floor_plans``: 16 seeded simulated buildings of another kind, added after every parameter
  was set: no corridor, rooms cut from the footprint by recursive partition walls and joined by
  doors to each other (:mod:`room_segmentation.simulation.floor_plans`). Its first run found
  the defect mended by the wall-stack rule.
* ``floor_plans_unseen``: the same 16 kinds of plan from other layout seeds, added after that
  rule and measured once, with no decision taken on it.

Map cases read ``DATA/ipa_room_segmentation/test_maps`` and ``DATA/rose2_luperto/full_maps``
where DATA is ``--data``, ``$ROOM_SEGMENTATION_DATA`` or ``../shared/data`` next to the
repository; nothing is copied.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
import os
from pathlib import Path
from typing import Callable

import numpy as np

SUITES = ('synthetic', 'ipa', 'rose2', 'ipa_trashbins', 'floor_plans', 'floor_plans_unseen')
SIMULATED_SUITES = ('synthetic', 'floor_plans', 'floor_plans_unseen')
"""The suites whose scans the simulator draws (their density is ``--points``)."""

IPA_MAPS = (
    'Freiburg101_scan', 'Freiburg52_scan', 'Freiburg79_scan', 'NLB', 'lab_a_scan', 'lab_b_scan',
    'lab_c_scan', 'lab_d_scan', 'lab_f_scan', 'lab_intel', 'lab_ipa', 'office_a', 'office_b',
    'office_c', 'office_d', 'office_e', 'office_f', 'office_g', 'office_h', 'office_i',
)
"""The 20 ipa maps with a ``<name>_gt_segmentation.png``."""

IPA_VARIANTS = {
    'ipa': (('', ('plain',)), ('_furnitures', ('furnished',))),
    'ipa_trashbins': (('_trashbins', ('trashbins',)),
                      ('_furnitures_trashbins', ('furnished', 'trashbins'))),
}
"""ipa suite -> (file name suffix, tags) of its variants of every map in :data:`IPA_MAPS`."""

IPA_VARIANTS_LEFT_OUT = {
    'lab_d_scan_furnitures_trashbins': 'not in the data',
    'lab_b_scan_furnitures_trashbins': 'drawn at 2/3 of the scale of its ground truth '
                                       '(649 x 243 px against 974 x 365)',
}
"""ipa variant -> why it is not a case."""

ROSE2_MAPS = ('freiburg_building52', 'freiburg_building101', 'g4s_y2', 'map_with_clutter')


@dataclass
class Scan:
    """What a case gives the benchmark.

    Attributes
    ----------
    points : (N, 3) float64 [m]
    gt_labels : (N,) int32
        Ground-truth room per point, -1 = none.
    gt_raster : (nx, ny) int32
        Ground-truth room per floor cell, -1 = none.
    origin : (2,) float64 [m]
        Corner of cell (0, 0) of ``gt_raster``.
    cell : float [m]
    """

    points: np.ndarray
    gt_labels: np.ndarray
    gt_raster: np.ndarray
    origin: np.ndarray
    cell: float


@dataclass
class Case:
    """One benchmark map: a name, its suite, tags and a loader that builds its scan."""

    name: str
    suite: str
    load: Callable[[], Scan]
    tags: tuple[str, ...] = field(default_factory=tuple)


def data_root(explicit: str | Path | None = None) -> Path:
    """The shared data folder: ``explicit``, ``$ROOM_SEGMENTATION_DATA`` or ../shared/data."""
    if explicit is not None:
        return Path(explicit)
    env = os.environ.get('ROOM_SEGMENTATION_DATA')
    if env:
        return Path(env)
    for base in (Path.cwd(), Path(__file__).resolve().parents[2]):
        candidate = base.parent / 'shared' / 'data'
        if candidate.is_dir():
            return candidate
    return Path('../shared/data')


# ------------------------------------------------------------------------------------------
# synthetic
# ------------------------------------------------------------------------------------------
SYNTHETIC_BUILDINGS: tuple[dict, ...] = (
    # Manhattan, axis-aligned or turned
    dict(n_north=3, n_south=2, clutter='normal'),
    dict(n_north=2, n_south=2, clutter='light', yaw_deg=17.0),
    dict(n_north=4, n_south=3, clutter='normal'),
    dict(n_north=3, n_south=0, clutter='light', yaw_deg=-38.0),
    dict(n_north=2, n_south=1, clutter='none'),
    dict(n_north=5, n_south=4, clutter='normal', yaw_deg=63.0),
    dict(n_north=3, n_south=3, clutter='normal', connecting_doors=0.6),
    dict(n_north=4, n_south=2, clutter='light', corridor_width=2.4),
    # non-Manhattan: slanted walls (30-60 deg), curved facade, sloped ceilings, any yaw
    dict(n_north=3, n_south=2, clutter='normal', slant_deg=35.0, yaw_deg=12.0,
         room_width=(4.0, 6.0)),
    dict(n_north=2, n_south=2, clutter='normal', slant_deg=40.0, sloped=True,
         room_width=(4.5, 6.5)),
    dict(n_north=3, n_south=1, clutter='light', curved_end=2.5, yaw_deg=-25.0),
    dict(n_north=2, n_south=2, clutter='normal', curved_end=3.0, slant_deg=30.0,
         sloped=True, room_width=(4.0, 6.0), yaw_deg=41.0),
    dict(n_north=4, n_south=3, clutter='normal', slant_deg=32.0, room_width=(4.0, 6.0),
         yaw_deg=73.0),
    dict(n_north=3, n_south=2, clutter='light', sloped=True, curved_end=2.0, yaw_deg=-61.0),
    dict(n_north=3, n_south=3, clutter='normal', slant_deg=45.0, room_width=(5.0, 7.0)),
    dict(n_north=2, n_south=1, clutter='normal', slant_deg=36.0, sloped=True,
         curved_end=2.5, room_width=(4.0, 6.0), yaw_deg=28.0),
    dict(n_north=3, n_south=2, clutter='normal', sloped=True, yaw_deg=9.0),
    dict(n_north=4, n_south=2, clutter='normal', slant_deg=30.0, curved_end=3.5,
         room_width=(4.0, 6.0), yaw_deg=-14.0),
    # heavily cluttered
    dict(n_north=3, n_south=2, clutter='heavy'),
    dict(n_north=2, n_south=2, clutter='heavy', yaw_deg=33.0),
    dict(n_north=4, n_south=3, clutter='heavy', sloped=True),
    dict(n_north=3, n_south=2, clutter='heavy', slant_deg=35.0, room_width=(4.0, 6.0),
         yaw_deg=-47.0),
    dict(n_north=3, n_south=1, clutter='heavy', curved_end=2.5),
    dict(n_north=3, n_south=3, clutter='heavy', yaw_deg=22.0),
)
"""Keyword arguments of :func:`room_segmentation.simulation.office_building`, one per case."""

MISSING_SCANNERS = {3: 0.3, 13: 0.3, 19: 0.3}
"""Synthetic case index -> fraction of tripods dropped (rooms seen only through doors)."""

FLOOR_PLAN_BUILDINGS: tuple[dict, ...] = (
    dict(clutter='normal'),
    dict(clutter='light', yaw_deg=23.0),
    dict(clutter='heavy'),
    dict(clutter='none', yaw_deg=-51.0),
    dict(clutter='normal', width=(16.0, 22.0), depth=(12.0, 16.0)),
    dict(clutter='normal', sloped=True, yaw_deg=8.0),
    dict(clutter='normal', extra_doors=0.6, double_doors=0.4),
    dict(clutter='light', room_area=(4.0, 14.0), min_side=1.8),
    # non-Manhattan: cuts turned up to 20-35 deg off the perpendicular
    dict(clutter='normal', slant_deg=25.0),
    dict(clutter='normal', slant_deg=35.0, yaw_deg=37.0),
    dict(clutter='heavy', slant_deg=20.0, yaw_deg=-12.0),
    dict(clutter='light', slant_deg=30.0, sloped=True),
    dict(clutter='normal', slant_deg=25.0, width=(16.0, 22.0), depth=(12.0, 16.0),
         yaw_deg=64.0),
    dict(clutter='heavy', slant_deg=30.0, extra_doors=0.6),
    dict(clutter='normal', slant_deg=20.0, room_area=(4.0, 14.0), min_side=1.8, yaw_deg=-29.0),
    dict(clutter='normal', slant_deg=35.0, sloped=True, double_doors=0.5),
)
"""Keyword arguments of :func:`room_segmentation.simulation.floor_plans.floor_plan_building`,
one per case of the ``floor_plans`` and ``floor_plans_unseen`` suites (case ``i``'s layout has
seed ``FLOOR_PLAN_SUITES[suite][0] + i``)."""

FLOOR_PLAN_SUITES = {'floor_plans': (500, 'floor_plan'),
                     'floor_plans_unseen': (600, 'unseen_plan')}
"""Floor-plan suite -> (layout seed of its case 0, case name prefix). Scan seeds are drawn as
for every suite (:func:`scan_seed_of`). ``floor_plans_unseen`` holds the same kinds of plan
from other seeds; it was added after the wall-stack rule that ``floor_plans`` led to, to be a
check no decision was taken on."""

FLOOR_PLAN_MISSING_SCANNERS = {6: 0.3, 13: 0.3}
"""Floor-plan case index -> fraction of tripods dropped (rooms seen only through doors)."""

SCAN_SEED_STRIDE = 1000
"""Scan seed ``k`` draws case ``i``'s scan from seed ``i + k * SCAN_SEED_STRIDE``."""


def scan_seed_of(index: int, scan_seed: int) -> int:
    """Seed of the scanner simulation of case ``index`` in scan draw ``scan_seed`` (0 = default).

    The building (layout, extrusion, ground truth) stays that of case ``index``; only the
    scan drawn from it changes: which tripods a room gets where there is a choice, which are
    dropped, the rays and the range noise.
    """
    if scan_seed < 0:
        raise ValueError(f'scan_seed must be >= 0, got {scan_seed}')
    return index + SCAN_SEED_STRIDE * scan_seed


def _floor_plan_case(suite: str, index: int, kwargs: dict, n_points: int,
                     scan_seed: int) -> Case:
    return Case(f'{FLOOR_PLAN_SUITES[suite][1]}_{index:02d}', suite,
                SyntheticLoader(index, kwargs, n_points, scan_seed, suite),
                synthetic_tags(kwargs, index, FLOOR_PLAN_MISSING_SCANNERS))


def synthetic_tags(kwargs: dict, index: int,
                   missing: dict[int, float] = MISSING_SCANNERS) -> tuple[str, ...]:
    """Descriptive tags of a simulated case (``missing``: its suite's dropped tripods)."""
    tags = []
    if kwargs.get('slant_deg') or kwargs.get('curved_end') or kwargs.get('sloped'):
        tags.append('non-manhattan')               # walls at 45-60 deg, curved or tilted
    if kwargs.get('sloped'):
        tags.append('sloped')
    if kwargs.get('yaw_deg'):
        tags.append('turned')
    if kwargs.get('clutter') == 'heavy':
        tags.append('heavy-clutter')
    if index in missing:
        tags.append('missing-tripods')
    return tuple(tags)


@dataclass(frozen=True)
class SyntheticLoader:
    """Builds synthetic case ``index`` (a picklable callable, so cases run in worker processes)."""

    index: int
    kwargs: dict
    n_points: int
    scan_seed: int = 0
    kind: str = 'synthetic'

    def __call__(self) -> Scan:
        from ..simulation import office_building, simulate
        from ..simulation.floor_plans import floor_plan_building

        if self.kind in FLOOR_PLAN_SUITES:
            layout = floor_plan_building(seed=FLOOR_PLAN_SUITES[self.kind][0] + self.index,
                                         **self.kwargs)
            missing = FLOOR_PLAN_MISSING_SCANNERS.get(self.index, 0.0)
        else:
            layout = office_building(seed=self.index, **self.kwargs)
            missing = MISSING_SCANNERS.get(self.index, 0.0)
        scan = simulate(layout, seed=scan_seed_of(self.index, self.scan_seed),
                        n_points=self.n_points, missing_scanners=missing)
        raster, origin = scan.gt_raster(0.05)
        return Scan(scan.points, scan.gt_labels, raster, origin, 0.05)


def _synthetic_case(index: int, kwargs: dict, n_points: int, scan_seed: int) -> Case:
    return Case(f'synthetic_{index:02d}', 'synthetic',
                SyntheticLoader(index, kwargs, n_points, scan_seed), synthetic_tags(kwargs, index))


# ------------------------------------------------------------------------------------------
# maps
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MapLoader:
    """Extrudes and scans one map (a picklable callable)."""

    map_path: Path
    gt_path: Path
    fmt: str
    seed: int
    points_per_m2: float | None = None

    def __call__(self) -> Scan:
        from ..simulation.maps import ExtrusionParams, extrude_map

        for p in (self.map_path, self.gt_path):
            if not p.is_file():
                raise FileNotFoundError(f'missing data file {p} (set --data)')
        params = None
        if self.points_per_m2 is not None:
            params = replace(ExtrusionParams(), points_per_m2=float(self.points_per_m2))
        s = extrude_map(self.map_path, self.gt_path, self.fmt, seed=self.seed, params=params)
        return Scan(s.points, s.gt_labels, s.gt_raster, s.origin, s.resolution)


def _map_case(name: str, suite: str, map_path: Path, gt_path: Path, fmt: str,
              tags: tuple[str, ...], seed: int, points_per_m2: float | None) -> Case:
    return Case(name, suite, MapLoader(map_path, gt_path, fmt, seed, points_per_m2), tags)


def build_suite(name: str, data: str | Path | None = None, n_points: int = 300_000,
                scan_seed: int = 0, map_density: float | None = None) -> list[Case]:
    """The cases of suite ``name`` (one of :data:`SUITES`).

    ``n_points`` is the size of each synthetic scan. ``map_density`` [points per m2 of free
    floor] is the density of the scans of the extruded maps (ipa, rose2); None =
    ``ExtrusionParams.points_per_m2``. ``scan_seed`` > 0 scans the same buildings again with
    other random draws (:func:`scan_seed_of`): the spread of the figures over draws is how
    much of a difference between two runs the scan's sampling alone explains.
    """
    scan_seed_of(0, scan_seed)                       # validate it once, before any work
    if map_density is not None and not (np.isfinite(map_density) and map_density > 0):
        raise ValueError(f'map_density must be > 0 points per m2, got {map_density}')
    if name == 'synthetic':
        return [_synthetic_case(i, kw, n_points, scan_seed)
                for i, kw in enumerate(SYNTHETIC_BUILDINGS)]
    if name in FLOOR_PLAN_SUITES:
        return [_floor_plan_case(name, i, kw, n_points, scan_seed)
                for i, kw in enumerate(FLOOR_PLAN_BUILDINGS)]
    root = data_root(data)
    if name in IPA_VARIANTS:
        folder = root / 'ipa_room_segmentation' / 'test_maps'
        cases = []
        for k, base in enumerate(IPA_MAPS):
            gt = folder / f'{base}_gt_segmentation.png'
            seed = scan_seed_of(k, scan_seed)     # a map's variants: the same scan draw
            for suffix, tags in IPA_VARIANTS[name]:
                if base + suffix not in IPA_VARIANTS_LEFT_OUT:
                    cases.append(_map_case(base + suffix, name, folder / f'{base}{suffix}.png',
                                           gt, 'ipa', tags, seed, map_density))
        return cases
    if name == 'rose2':
        folder = root / 'rose2_luperto' / 'full_maps'
        return [_map_case(m, 'rose2', folder / m / '0_Map.png', folder / m / 'gt_used.png',
                          'rose2', ('slam',), scan_seed_of(k, scan_seed), map_density)
                for k, m in enumerate(ROSE2_MAPS)]
    raise ValueError(f'unknown suite {name!r}; choose from {", ".join(SUITES)}')
