#!/usr/bin/env python3
"""Multi-storey clouds: synthetic buildings stacked into one cloud, every storey segmented.

    .venv/bin/python bench/storeys.py [--stacks synthetic_00+synthetic_08,...] [--slab 0.3]
                                      [--no-ground]

Each stack puts the buildings one above the other, lowest first, each ``--slab`` metres above
the highest point of the one below (a floor slab with no points of its own: the scans of the
suite have a ceiling and a floor). The cloud is segmented with ``segment_storeys`` (what the CLI
runs without ``--storey``), and every building is scored on its own points against its own
ground truth, as the benchmark scores it (docs/evaluation.md); next to it, the same building
segmented alone, at the height it has in the stack. ``--no-ground`` leaves out the points of
the lowest building within 0.1 m of its floor (a mapping stack that removed the ground); that
building is then scored on the points kept. Default parameters, one run each (the figures are
deterministic). Prints a Markdown table for docs/evaluation.md.
"""

from __future__ import annotations

import argparse

import numpy as np

from room_segmentation.core import SegmentationError, segment_rooms, segment_storeys
from room_segmentation.evaluation.metrics import evaluate_points
from room_segmentation.evaluation.suites import build_suite

DEFAULT_STACKS = ('synthetic_00+synthetic_08', 'synthetic_08+synthetic_04+synthetic_00',
                  'synthetic_11+synthetic_09', 'synthetic_16+synthetic_20')


def _score(scan, points, labels, keep) -> tuple:
    m = evaluate_points(points, labels, scan.gt_raster, scan.origin, scan.cell,
                        scan.gt_labels[keep])
    return m.n_pred_rooms, m.n_gt_rooms, m.room_errors, m.iou_mean_gt, m.ari


def _row(stack: str, storey: int, name: str, n_storeys: int, scored: tuple,
         alone: tuple) -> str:
    found, true, errors, iou, ari = scored
    a_found, _, a_errors, a_iou, _ = alone
    return (f'| {stack} | {n_storeys} | {storey} | {name} | {found} / {true} | {errors} | '
            f'{iou:.1f} | {ari:.3f} | {a_found} / {true}, {a_errors}, {a_iou:.1f} |')


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--stacks', default=','.join(DEFAULT_STACKS),
                    help='comma-separated stacks, each NAME+NAME+... lowest first')
    ap.add_argument('--slab', type=float, default=0.3, help='slab thickness [m]')
    ap.add_argument('--no-ground', action='store_true',
                    help="leave out the lowest building's points within 0.1 m of its floor")
    args = ap.parse_args(argv)
    stacks = [s.split('+') for s in args.stacks.split(',') if s]
    wanted = {name for stack in stacks for name in stack}
    cases = {c.name: c for c in build_suite('synthetic') if c.name in wanted}
    missing = wanted - set(cases)
    if missing:
        ap.error(f'not in the synthetic suite: {", ".join(sorted(missing))}')
    scans = {name: cases[name].load() for name in sorted(wanted)}
    print('| stack | storeys found | storey | building | rooms found / true | room errors | '
          'IoU mean gt | ARI | alone: found / true, errors, IoU |')
    print('|---|---|---|---|---|---|---|---|---|')
    for stack in stacks:
        parts, kept, base = [], [], 0.0
        for k, name in enumerate(stack):
            pts = scans[name].points.copy()
            pts[:, 2] += base - pts[:, 2].min()
            base = pts[:, 2].max() + args.slab
            keep = np.ones(len(pts), dtype=bool)
            if args.no_ground and k == 0:
                keep = pts[:, 2] > pts[:, 2].min() + 0.1
            parts.append(pts[keep])
            kept.append(keep)
        cloud = np.vstack(parts)
        label = '+'.join(stack)
        try:
            building = segment_storeys(cloud)
        except SegmentationError as exc:
            print(f'| {label} | - | - | - | {exc} | | | | |')
            continue
        n_storeys = len(building.storeys)
        labels = building.labels
        start = 0
        for k, (name, pts, keep) in enumerate(zip(stack, parts, kept)):
            mine = labels[start:start + len(pts)]
            start += len(pts)
            scan = scans[name]
            # alone: the same points, at the same height (the grid's z phase is the same)
            print(_row(label, k, name, n_storeys, _score(scan, scan.points[keep], mine, keep),
                       _score(scan, scan.points[keep], segment_rooms(pts).labels, keep)))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
