#!/usr/bin/env python3
"""Storey detection on every benchmark map: alone, on a copy of itself, and overhanging it.

    .venv/bin/python bench/storey_detection.py [--suites synthetic,ipa,rose2] [--jobs 2]
                                               [--slab 0.3] [--overhang 0.5]

For each map the scan is given to ``storeys.find_storeys`` (on the occupancy grid the pipeline
gives it, ``pipeline.storey_occupancy``, default parameters) four ways: alone (one storey
expected), with a copy of itself ``--slab`` metres above its highest point (two expected),
with that copy also moved along x by ``--overhang`` times the map's x extent, so that part of
the upper storey has nothing under it (two expected), and on the copy with the lower map's
points within 0.1 m of its floor left out (the ground removed by a mapping stack; two
expected). Prints a Markdown table of the counts per suite and the maps where a
count is not the expected one, for docs/method.md ("Storeys").
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from room_segmentation.core import SegmentationParams, storeys, voxel_grid
from room_segmentation.core.pipeline import storey_occupancy
from room_segmentation.evaluation.suites import build_suite

WAYS = ('alone', 'on a copy', 'overhanging', 'on a copy, no ground')
EXPECTED = (1, 2, 2, 2)


def _count(points: np.ndarray, params: SegmentationParams) -> int:
    grid = voxel_grid.make_grid(points, params.voxel_size, params.max_voxels, params.grid_phase)
    occupied = voxel_grid.occupancy(grid, voxel_grid.voxel_indices(grid, points))
    return storeys.find_storeys(points, storey_occupancy(occupied, params),
                                float(grid.origin[2]), params.voxel_size,
                                params.storey_min_height, params.storey_min_share).count


def _detect(job: tuple) -> tuple:
    suite, name, slab, overhang = job
    case = next(c for c in build_suite(suite) if c.name == name)
    points = case.load().points
    points = points[np.all(np.isfinite(points), axis=1)]
    params = SegmentationParams()
    copy = points + [0.0, 0.0, points[:, 2].max() - points[:, 2].min() + slab]
    moved = copy + [overhang * float(np.ptp(points[:, 0])), 0.0, 0.0]
    ground = points[:, 2] <= points[:, 2].min() + 0.1
    counts = tuple(_count(cloud, params) for cloud in
                   (points, np.vstack([points, copy]), np.vstack([points, moved]),
                    np.vstack([points[~ground], copy])))
    return suite, name, counts


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--suites', default='synthetic,ipa,rose2')
    ap.add_argument('--jobs', type=int, default=2)
    ap.add_argument('--slab', type=float, default=0.3, help='slab thickness [m]')
    ap.add_argument('--overhang', type=float, default=0.5,
                    help='shift of the overhanging copy, times the x extent')
    args = ap.parse_args(argv)
    jobs = [(suite, case.name, args.slab, args.overhang)
            for suite in args.suites.split(',') for case in build_suite(suite)]
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        results = list(pool.map(_detect, jobs))
    print('| suite | maps | ' + ' | '.join(f'{w}: {e} storey{"s" * (e > 1)} found'
                                           for w, e in zip(WAYS, EXPECTED)) + ' |')
    print('|---|---|' + '---|' * len(WAYS))
    wrong = []
    for suite in args.suites.split(','):
        mine = [r for r in results if r[0] == suite]
        cells = []
        for k, expected in enumerate(EXPECTED):
            cells.append(f'{sum(r[2][k] == expected for r in mine)} / {len(mine)}')
        print(f'| {suite} | {len(mine)} | ' + ' | '.join(cells) + ' |')
        wrong += [(r[1], w, r[2][k]) for r in mine for k, w in enumerate(WAYS)
                  if r[2][k] != EXPECTED[k]]
    print()
    for name, way, count in wrong:
        print(f'* {name}, {way}: {count} storeys')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
