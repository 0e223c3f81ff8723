#!/usr/bin/env python3
"""The walls-placed grid against the same grid moved by half a voxel, and a medoid of the four.

    .venv/bin/python bench/phase_offsets.py SUITE [--scan-seed K] [--jobs N] [--data DIR]
        [--json OUT.json]

``grid_phase=walls`` puts the x/y voxel boundaries where the walls fill the fewest columns
(docs/method.md). This study segments every case of SUITE four times: with that phase, and with
it moved by half a voxel along x, along y and along both. The last row of the table picks, per
case, the run that agrees most with the other three (the medoid: the largest sum of adjusted
Rand indices between its point labels and theirs, on 100 000 points drawn with seed 0), a
consensus that needs no ground truth and costs four runs. Default parameters otherwise; the
figures are those of the benchmark (docs/evaluation.md, "Grid phase").

The offset is applied by wrapping ``room_segmentation.core.voxel_grid._wall_phase`` inside each
worker process: a study hook, not a parameter of the package.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import sys
import time

import numpy as np

from room_segmentation.evaluation.suites import SUITES

OFFSETS = ((0.0, 0.0), (0.5, 0.0), (0.0, 0.5), (0.5, 0.5))
"""Moves of the walls phase [voxels], x and y; the first is the default grid."""
LABELS = ('walls phase (default)', '+ half a voxel in x', '+ half a voxel in y',
          '+ half a voxel in x and y')


def _case(job: tuple) -> dict:
    """Metrics of each offset and the pairwise ARI of their labels, for one case."""
    suite, index, scan_seed, data = job
    from room_segmentation.core import SegmentationError, segment_rooms, voxel_grid
    from room_segmentation.evaluation.metrics import (
        adjusted_rand_index,
        floor_metrics,
        rasterize_labels,
    )
    from room_segmentation.evaluation.suites import build_suite

    case = build_suite(suite, data=data, scan_seed=scan_seed)[index]
    scan = case.load()
    wall_phase = voxel_grid._wall_phase
    labels, runs = [], []
    try:
        for dx, dy in OFFSETS:
            def moved(points, floor, voxel_size, *args, _d=(dx, dy), **kwargs):
                offset = wall_phase(points, floor, voxel_size, *args, **kwargs)
                return (offset + np.asarray(_d) * voxel_size) % voxel_size
            voxel_grid._wall_phase = moved
            started, peak = time.perf_counter(), 0
            try:
                seg = segment_rooms(scan.points)
                lab, peak = seg.labels, max(s.peak_rss_bytes for s in seg.stages)
            except SegmentationError:
                lab = np.full(len(scan.points), -1, dtype=np.int32)
            pred = rasterize_labels(scan.points[:, :2], lab, scan.origin, scan.cell,
                                    scan.gt_raster.shape)
            # one run in the benchmark's result format, so that summarize() pools the runs
            runs.append({'metrics': floor_metrics(scan.gt_raster, pred).to_dict(),
                         'seconds': time.perf_counter() - started, 'peak_rss_bytes': peak})
            labels.append(lab)
    finally:
        voxel_grid._wall_phase = wall_phase
    rng = np.random.default_rng(0)
    sub = rng.choice(len(labels[0]), min(100_000, len(labels[0])), replace=False)
    ari = np.zeros((len(OFFSETS), len(OFFSETS)))
    for i in range(len(OFFSETS)):
        for j in range(i + 1, len(OFFSETS)):
            ari[i, j] = ari[j, i] = adjusted_rand_index(labels[i][sub], labels[j][sub])
    return {'name': case.name, 'runs': runs, 'ari': ari.tolist(),
            'medoid': int(np.argmax(ari.sum(axis=1)))}


def table(results: list[dict]) -> str:
    """Markdown: room errors pooled, precision / recall / IoU means over the cases.

    Each row is :func:`room_segmentation.evaluation.benchmark.summarize` over one run per case.
    """
    from room_segmentation.evaluation.benchmark import summarize

    lines = ['| grid | room errors | room error rate % | precision micro | recall micro '
             '| IoU mean gt |', '|---|---|---|---|---|---|']
    picks = [(label, [k] * len(results)) for k, label in enumerate(LABELS)]
    picks.append(('medoid of the four', [r['medoid'] for r in results]))
    for label, chosen in picks:
        total = summarize([r['runs'][k] for r, k in zip(results, chosen)])
        means = (total['precision_micro'], total['recall_micro'], total['iou_mean_gt'])
        lines.append(f'| {label} | {total["room_errors"]} | '
                     f'{total["room_error_rate_pooled"]:.1f} | '
                     + ' | '.join(f'{v:.2f}' for v in means) + ' |')
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('suite', choices=SUITES)
    ap.add_argument('--scan-seed', type=int, default=0)
    ap.add_argument('--jobs', type=int, default=2)
    ap.add_argument('--data', default=None, help='data folder of the map suites')
    ap.add_argument('--json', default=None, help='also write the per-case results here')
    args = ap.parse_args(argv)
    from room_segmentation.evaluation.suites import build_suite

    try:
        n = len(build_suite(args.suite, data=args.data, scan_seed=args.scan_seed))
    except (OSError, ValueError) as exc:
        print(f'phase_offsets: error: {exc}', file=sys.stderr)
        return 1
    jobs = [(args.suite, i, args.scan_seed, args.data) for i in range(n)]
    with mp.get_context('spawn').Pool(max(1, args.jobs), maxtasksperchild=1) as pool:
        results = sorted(pool.imap_unordered(_case, jobs), key=lambda r: r['name'])
    if args.json:
        with open(args.json, 'w') as f:
            json.dump(results, f, indent=1)
    print(table(results))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
