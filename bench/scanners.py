#!/usr/bin/env python3
"""Quality of segment_rooms when the synthetic buildings are scanned by other kinds of scanner.

    .venv/bin/python bench/scanners.py [--maps synthetic_00,synthetic_08] [--points 600000]
        [--config PARAMS.yaml] [--param open_wall_min_height=0]

The synthetic suite scans every building from tripods (1.3-1.7 m, -75..90 deg, one per 30 m2
of room; the first row of each building is exactly the suite's scan). Robot mapping stacks see
a building differently: a lidar with a narrow vertical field of view, low on a robot or on a
backpack, at many places. Each building of the suite (same layout and seed) is scanned again
with each setup below and segmented with the given parameters (default: the defaults). The
figures are those of the benchmark (docs/evaluation.md); one run each (the quality figures are
deterministic; no time is measured).
"""

from __future__ import annotations

import argparse

import numpy as np

from room_segmentation.core import SegmentationError, segment_rooms
from room_segmentation.evaluation.commands import _params
from room_segmentation.evaluation.metrics import evaluate_points
from room_segmentation.evaluation.suites import MISSING_SCANNERS, SYNTHETIC_BUILDINGS
from room_segmentation.simulation import (
    ScannerModel,
    office_building,
    place_scanners,
    simulate,
)

SETUPS: dict[str, tuple[ScannerModel, float | None, float]] = {
    # name: (scanner, mount height [m] or None for tripods, floor area per position [m2])
    'tripods (suite)': (ScannerModel(), None, 30.0),
    'tripods, -60..60 deg': (ScannerModel(min_elevation_deg=-60.0, max_elevation_deg=60.0),
                             None, 30.0),
    'backpack 1.8 m, -45..45 deg': (ScannerModel(min_elevation_deg=-45.0,
                                                 max_elevation_deg=45.0), 1.8, 8.0),
    'robot 0.8 m, -25..15 deg': (ScannerModel(min_elevation_deg=-25.0, max_elevation_deg=15.0),
                                 0.8, 8.0),
    'robot 0.5 m, -15..15 deg': (ScannerModel(min_elevation_deg=-15.0, max_elevation_deg=15.0),
                                 0.5, 8.0),
}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--maps', default='synthetic_00,synthetic_08',
                    help='comma-separated synthetic suite buildings')
    ap.add_argument('--points', type=int, default=300_000,
                    help='points per scan (the suite has 300000)')
    ap.add_argument('--config', default=None, help='parameters YAML (default: the defaults)')
    ap.add_argument('--param', action='append', default=[], metavar='NAME=VALUE')
    args = ap.parse_args(argv)
    params = _params(args)
    names = [f'synthetic_{k:02d}' for k in range(len(SYNTHETIC_BUILDINGS))]
    wanted = [m for m in args.maps.split(',') if m]
    for name in wanted:
        if name not in names:
            ap.error(f'unknown building {name!r}; the synthetic suite has {", ".join(names)}')
    totals = {setup: [0, 0, []] for setup in SETUPS}
    print('| building | scanner | positions | points | rooms found / true | room errors '
          '| IoU mean gt | ARI |')
    print('|---|---|---|---|---|---|---|---|')
    for name in wanted:
        index = names.index(name)
        for setup, (model, height, per_area) in SETUPS.items():
            layout = office_building(seed=index, **SYNTHETIC_BUILDINGS[index])
            positions = None                    # tripods: placed by simulate, as in the suite
            if height is not None:
                positions = place_scanners(layout, np.random.default_rng(index),
                                           per_room_area=per_area)
                positions[:, 2] = height
            scan = simulate(layout, seed=index, n_points=args.points, scanner=model,
                            scanner_positions=positions, per_room_area=per_area,
                            missing_scanners=MISSING_SCANNERS.get(index, 0.0)
                            if height is None else 0.0)
            raster, origin = scan.gt_raster(0.05)
            try:
                seg = segment_rooms(scan.points, params)
            except SegmentationError as err:
                print(f'| {name} | {setup} | {len(scan.scanner_positions)} | {len(scan.points)} '
                      f'| error: {err} | | | |')
                continue
            m = evaluate_points(scan.points, seg.labels, raster, origin, 0.05,
                                gt_labels=scan.gt_labels)
            totals[setup][0] += m.room_errors
            totals[setup][1] += m.n_gt_rooms
            totals[setup][2].append(m.iou_mean_gt)
            print(f'| {name} | {setup} | {len(scan.scanner_positions)} | {len(scan.points)} '
                  f'| {seg.n_rooms} / {m.n_gt_rooms} | {m.room_errors} | {m.iou_mean_gt:.1f} '
                  f'| {m.ari:.3f} |', flush=True)
    print()
    print('| scanner | room errors / rooms | IoU mean gt (mean over buildings) |')
    print('|---|---|---|')
    for setup, (errors, rooms, ious) in totals.items():
        mean = f'{np.mean(ious):.1f}' if ious else '-'
        print(f'| {setup} | {errors} / {rooms} | {mean} |')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
