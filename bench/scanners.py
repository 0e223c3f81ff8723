#!/usr/bin/env python3
"""Quality of segment_rooms when the benchmark's buildings are scanned by other kinds of scanner.

    .venv/bin/python bench/scanners.py [--suite synthetic|ipa|rose2] [--maps a,b,...]
        [--setups tripods,tripods60,backpack,robot08,robot05] [--data DIR]
        [--config PARAMS.yaml] [--param open_wall_min_height=0]

The benchmark scans every building from tripods (1.3-1.7 m, -75..90 deg; one per 30 m2 of room
in the synthetic suite, per 40 m2 or 12 m of diagonal in the extruded maps). Robot mapping
stacks see a building differently: a lidar with a narrow vertical field of view, low on a
robot or on a backpack, at many places. Each building of the suite (same layout or map, same
seed) is scanned again with each setup below and segmented with the given parameters
(default: the defaults). The first row of each building is exactly the suite's scan. The
figures are those of the benchmark (docs/evaluation.md); one run each (the quality figures are
deterministic; no time is measured).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass

from _cases import add_case_arguments, chosen_cases
import numpy as np

from room_segmentation.core import SegmentationError, segment_rooms
from room_segmentation.evaluation.metrics import evaluate_points
from room_segmentation.evaluation.suites import MISSING_SCANNERS
from room_segmentation.simulation import (
    ScannerModel,
    office_building,
    place_scanners,
    simulate,
)
from room_segmentation.simulation.maps import ExtrusionParams, extrude_map


@dataclass(frozen=True)
class Setup:
    """A scanner and where it stands: tripods (``height`` None) or a fixed mount height."""

    scanner: ScannerModel
    height: float | None = None
    area_per_position: float = 8.0      # [m2] of room floor per position (mounted setups)
    length_per_position: float = 4.0    # [m] of room diagonal per position (extruded maps)


SETUPS: dict[str, tuple[str, Setup]] = {
    # key: (label, setup)
    'tripods': ('tripods (suite)', Setup(ScannerModel())),
    'tripods60': ('tripods, -60..60 deg', Setup(ScannerModel(min_elevation_deg=-60.0,
                                                             max_elevation_deg=60.0))),
    'backpack': ('backpack 1.8 m, -45..45 deg', Setup(ScannerModel(min_elevation_deg=-45.0,
                                                                   max_elevation_deg=45.0),
                                                      1.8)),
    'robot08': ('robot 0.8 m, -25..15 deg', Setup(ScannerModel(min_elevation_deg=-25.0,
                                                               max_elevation_deg=15.0), 0.8)),
    'robot05': ('robot 0.5 m, -15..15 deg', Setup(ScannerModel(min_elevation_deg=-15.0,
                                                               max_elevation_deg=15.0), 0.5)),
}


def _synthetic_scan(loader, setup: Setup):
    """(points, gt_labels, gt_raster, origin, cell, positions) of a synthetic case (its loader)."""
    index = loader.index
    layout = office_building(seed=index, **loader.kwargs)
    positions = None                                # tripods: placed by simulate, as in the suite
    if setup.height is not None:
        positions = place_scanners(layout, np.random.default_rng(index),
                                   per_room_area=setup.area_per_position)
        positions[:, 2] = setup.height
    scan = simulate(layout, seed=index, n_points=loader.n_points, scanner=setup.scanner,
                    scanner_positions=positions,
                    missing_scanners=MISSING_SCANNERS.get(index, 0.0) if positions is None
                    else 0.0)
    raster, origin = scan.gt_raster(0.05)
    return scan.points, scan.gt_labels, raster, origin, 0.05, len(scan.scanner_positions)


def _map_scan(loader, setup: Setup):
    """The same, for a map case of the ipa or rose2 suite (its MapLoader)."""
    params = ExtrusionParams()
    if setup.height is not None:
        params = ExtrusionParams(area_per_scanner=setup.area_per_position,
                                 length_per_scanner=setup.length_per_position,
                                 scanner_height=setup.height)
    s = extrude_map(loader.map_path, loader.gt_path, loader.fmt, seed=loader.seed, params=params,
                    scanner=setup.scanner)
    return s.points, s.gt_labels, s.gt_raster, s.origin, s.resolution, len(s.scanner_positions)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_case_arguments(ap, 'synthetic', 'synthetic_00,synthetic_08')
    ap.add_argument('--setups', default=','.join(SETUPS),
                    help=f'comma-separated scanner setups (default: all of {", ".join(SETUPS)})')
    ap.add_argument('--points', type=int, default=300_000,
                    help='points per synthetic scan (the suite has 300000)')
    args = ap.parse_args(argv)
    params, cases = chosen_cases(ap, args, n_points=args.points)
    keys = [k for k in args.setups.split(',') if k]
    for key in keys:
        if key not in SETUPS:
            ap.error(f'unknown setup {key!r}; choose from {", ".join(SETUPS)}')
    totals = {key: [0, 0, []] for key in keys}
    print('| building | scanner | positions | points | rooms found / true | room errors '
          '| IoU mean gt | ARI |')
    print('|---|---|---|---|---|---|---|---|')
    for case in cases:
        name = case.name
        for key in keys:
            label, setup = SETUPS[key]
            if args.suite == 'synthetic':
                scan = _synthetic_scan(case.load, setup)
            else:
                scan = _map_scan(case.load, setup)
            points, gt_labels, raster, origin, cell, n_positions = scan
            try:
                seg = segment_rooms(points, params)
            except SegmentationError as err:
                print(f'| {name} | {label} | {n_positions} | {len(points)} | error: {err} '
                      f'| | | |')
                continue
            m = evaluate_points(points, seg.labels, raster, origin, cell, gt_labels=gt_labels)
            totals[key][0] += m.room_errors
            totals[key][1] += m.n_gt_rooms
            totals[key][2].append(m.iou_mean_gt)
            print(f'| {name} | {label} | {n_positions} | {len(points)} '
                  f'| {seg.n_rooms} / {m.n_gt_rooms} | {m.room_errors} | {m.iou_mean_gt:.1f} '
                  f'| {m.ari:.3f} |', flush=True)
    print()
    print('| scanner | room errors / rooms | IoU mean gt (mean over buildings) |')
    print('|---|---|---|')
    for key, (errors, rooms, ious) in totals.items():
        mean = f'{np.mean(ious):.1f}' if ious else '-'
        print(f'| {SETUPS[key][0]} | {errors} / {rooms} | {mean} |')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
