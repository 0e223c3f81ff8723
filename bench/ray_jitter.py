#!/usr/bin/env python3
"""How far a floating-point-sized change in the simulated rays carries (a table for docs/).

    .venv/bin/python bench/ray_jitter.py [--suite ipa] [--maps office_e,lab_f_scan]
        [--scale 1e-5] [--data DIR] [--param NAME=VALUE]

Each map is scanned twice with the suite's seed: as in the benchmark, and with every ray
direction multiplied by ``1 + scale`` before it is cast (the rays are float32, so 1e-7 is about
one unit in the last place, 1e-5 a hundred). Both clouds are segmented with the same
parameters. The table gives, per map:

* whether the two scans have the same number of points (a hit gained or lost would shift the
  seeded range noise of every later ray);
* the share of points moved by more than 0.1 mm and the largest move;
* the share of points in another room (room ids matched between the runs first), and the room
  errors and IoU of both runs.

It separates the two places where a machine's arithmetic can enter: the simulator (the ray
caster's float32 results) and the pipeline (a point that crosses a voxel boundary). The ray
caster is wrapped at ``room_segmentation.simulation.scanner._cast``, the one place that hands
the rays to open3d. One run each (the figures are deterministic; no time is measured).
"""

from __future__ import annotations

import argparse

from _cases import add_case_arguments, chosen_cases
import numpy as np

from room_segmentation.core import SegmentationError, segment_rooms
from room_segmentation.evaluation.metrics import evaluate_points
import room_segmentation.simulation.scanner as scanner


def _scan(loader, scale: float):
    """The case's scan, with the ray directions scaled by ``1 + scale`` (0 = as in the suite)."""
    cast = scanner._cast

    def scaled(scene, o3c, origin, dirs, max_range):
        return cast(scene, o3c, origin, dirs * (1.0 + scale), max_range)

    if scale:
        scanner._cast = scaled
    try:
        return loader()
    finally:
        scanner._cast = cast


def _relabelled_share(a: np.ndarray, b: np.ndarray) -> float:
    """Share of points whose room differs between two labelings of the same points.

    Room ids are arbitrary, so each room of ``a`` (and -1, unlabelled) is first matched to the
    label of ``b`` that most of its points carry; a point differs when its ``b`` label is not
    the match of its ``a`` label. A merge of two rooms of ``a`` is seen from ``b``'s side, so
    callers take the larger of both directions.
    """
    pairs, count = np.unique(np.stack([a, b]), axis=1, return_counts=True)
    order = np.lexsort((-count, pairs[0]))          # per label of a, its commonest b first
    first = np.ones(len(order), dtype=bool)
    first[1:] = pairs[0][order][1:] != pairs[0][order][:-1]
    agree = count[order][first].sum()
    return 1.0 - agree / len(a)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_case_arguments(ap, 'ipa', 'office_e,lab_f_scan')
    ap.add_argument('--scale', type=float, default=1e-5,
                    help='relative change of every ray direction')
    args = ap.parse_args(argv)
    params, cases = chosen_cases(ap, args)
    print(f'| map | points | same count | moved > 0.1 mm % | largest move mm '
          f'| in another room % (points) | room errors | IoU mean gt '
          f'| IoU, rays x (1 + {args.scale:g}) |')
    print('|---|---|---|---|---|---|---|---|---|')
    for case in cases:
        name = case.name
        base = _scan(case.load, 0.0)
        moved = _scan(case.load, args.scale)
        same = len(base.points) == len(moved.points)
        n = min(len(base.points), len(moved.points))
        shift = np.linalg.norm(base.points[:n] - moved.points[:n], axis=1)
        try:
            labels = [segment_rooms(s.points, params).labels for s in (base, moved)]
        except SegmentationError as err:
            print(f'| {name} | {len(base.points)} | error: {err} | | | | | | |')
            continue
        scores = [evaluate_points(s.points, lab, s.gt_raster, s.origin, s.cell,
                                  gt_labels=s.gt_labels) for s, lab in zip((base, moved), labels)]
        differ = max(_relabelled_share(*labels), _relabelled_share(*labels[::-1])) \
            if same else float('nan')
        moved_rooms = f'{differ * 100:.2f} ({round(differ * n)})' if same else '-'
        errors = ' / '.join(str(m.room_errors) for m in scores)
        print(f'| {name} | {len(base.points)} | {"yes" if same else "no"} '
              f'| {np.mean(shift > 1e-4) * 100:.2f} | {shift.max() * 1e3:.2f} | {moved_rooms} '
              f'| {errors} | {scores[0].iou_mean_gt:.3f} | {scores[1].iou_mean_gt:.3f} |',
              flush=True)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
