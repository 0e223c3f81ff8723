#!/usr/bin/env python3
"""Room heights and volumes against the ceilings of the synthetic suite's layouts.

    .venv/bin/python bench/heights.py [--jobs 2] [--scan-seed 0] [--no-floor]

Segments each synthetic building (default parameters). Each room found stands for the
ground-truth room that holds most of its points; its true clear height is that room's ceiling
at the centroid of its footprint (the mean height of a planar ceiling over the room) above the
floor (z = 0). Prints, per building and over the suite, the rooms compared, the median and
90th percentile and largest |height_m - true height| and the same of |volume_m3 / area_m2 -
true height| (the mean height the volume implies), in cm. Rooms that are split into several
segments are compared once per segment; rooms merged into one segment once, as the room
holding most of its points. ``--no-floor`` leaves out the points within 0.1 m of the floor (a
mapping stack that removed the ground; the pipeline lays a floor at the walls' feet).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp

import numpy as np


def _measure(job: tuple) -> dict:
    index, kwargs, n_points, scan_seed, no_floor = job
    from room_segmentation.core import segment_rooms
    from room_segmentation.evaluation.suites import MISSING_SCANNERS, scan_seed_of
    from room_segmentation.simulation import office_building, simulate
    from room_segmentation.simulation.geometry import centroid

    layout = office_building(seed=index, **kwargs)
    scan = simulate(layout, seed=scan_seed_of(index, scan_seed), n_points=n_points,
                    missing_scanners=MISSING_SCANNERS.get(index, 0.0))
    keep = scan.points[:, 2] > 0.1 if no_floor else np.ones(len(scan.points), dtype=bool)
    seg = segment_rooms(scan.points[keep])
    gt_labels = scan.gt_labels[keep]
    height_err, volume_err = [], []
    for room in seg.rooms:
        gt = gt_labels[(seg.labels == room.room_id) & (gt_labels >= 0)]
        if len(gt) == 0 or not np.isfinite(room.height_m):
            continue
        truth = layout.rooms[int(np.bincount(gt).argmax())]
        poly = truth.polygon
        true_height = float(truth.ceiling.z(centroid(poly)[None], centroid(poly))[0])
        height_err.append(abs(room.height_m - true_height))
        volume_err.append(abs(room.volume_m3 / room.area_m2 - true_height))
    return {'name': f'synthetic_{index:02d}', 'height': height_err, 'volume': volume_err}


def _cells(errors: list[float]) -> str:
    if not errors:
        return '- | - | -'
    cm = 100.0 * np.asarray(errors)
    return f'{np.median(cm):.1f} | {np.percentile(cm, 90):.1f} | {cm.max():.1f}'


def main(argv: list[str] | None = None) -> int:
    from room_segmentation.evaluation.suites import SYNTHETIC_BUILDINGS

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--jobs', type=int, default=2)
    ap.add_argument('--scan-seed', type=int, default=0)
    ap.add_argument('--points', type=int, default=300_000)
    ap.add_argument('--no-floor', action='store_true',
                    help='leave out the points within 0.1 m of the floor')
    args = ap.parse_args(argv)
    jobs = [(index, kwargs, args.points, args.scan_seed, args.no_floor)
            for index, kwargs in enumerate(SYNTHETIC_BUILDINGS)]
    with mp.get_context('spawn').Pool(args.jobs, maxtasksperchild=1) as pool:
        rows = pool.map(_measure, jobs)
    print('| building | rooms compared | height error median cm | 90 % | max '
          '| volume / area error median cm | 90 % | max |')
    print('|' + '---|' * 8)
    for r in rows:
        print(f"| {r['name']} | {len(r['height'])} | {_cells(r['height'])} "
              f"| {_cells(r['volume'])} |")
    heights = [e for r in rows for e in r['height']]
    volumes = [e for r in rows for e in r['volume']]
    print(f'| **all {len(rows)}** | {len(heights)} | {_cells(heights)} | {_cells(volumes)} |')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
