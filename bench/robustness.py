#!/usr/bin/env python3
"""Quality of segment_rooms on perturbed copies of simulated buildings (a table for docs/).

    .venv/bin/python bench/robustness.py [--maps synthetic_00,synthetic_08] [--seed 0]

Each building of the synthetic suite (seeded ray-cast scan with ground truth) is segmented as
it is and after one perturbation at a time: a georeferenced frame, a turn about z, a tilt,
Gaussian range noise, thinning, uniform random points in the bounding box, stray points far
away. The figures are those of the benchmark (docs/evaluation.md), computed on the original
points, so a perturbation that moves points is judged where the points belong; added points are
not scored. Default parameters throughout, one run each (the quality figures are deterministic;
no time is measured).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

import numpy as np

from room_segmentation.core import SegmentationError, segment_rooms
from room_segmentation.evaluation.metrics import evaluate_points
from room_segmentation.evaluation.suites import build_suite

Perturbation = Callable[[np.ndarray, np.random.Generator], tuple[np.ndarray, np.ndarray]]


def _rotation(axis: int, degrees: float) -> np.ndarray:
    a = np.deg2rad(degrees)
    c, s = np.cos(a), np.sin(a)
    i, j = [k for k in range(3) if k != axis]
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


def _moved(f):
    """A perturbation that moves every point (all points scored)."""
    return lambda p, rng: (f(p, rng), np.ones(len(p), dtype=bool))


def _about_centre(r: np.ndarray):
    return _moved(lambda p, rng: (p - p.mean(axis=0)) @ r.T + p.mean(axis=0))


def _added(make):
    """A perturbation that appends points (only the original ones scored)."""
    def apply(p, rng):
        extra = make(p, rng)
        return np.vstack([p, extra]), np.r_[np.ones(len(p), bool), np.zeros(len(extra), bool)]
    return apply


def _uniform(share: float):
    return _added(lambda p, rng: rng.uniform(p.min(axis=0), p.max(axis=0),
                                             (int(share * len(p)), 3)))


def _thinned(keep: float):
    def apply(p, rng):
        mask = rng.random(len(p)) < keep
        return p[mask], mask
    return apply


PERTURBATIONS: dict[str, Perturbation] = {
    'as scanned': _moved(lambda p, rng: p),
    'UTM frame (+5e5, +5.5e6, +312 m)': _moved(lambda p, rng: p + [5.0e5, 5.5e6, 312.0]),
    'turned 37 deg about z': _about_centre(_rotation(2, 37.0)),
    'tilted 2 deg': _about_centre(_rotation(0, 2.0)),
    'tilted 5 deg': _about_centre(_rotation(0, 5.0)),
    'range noise 3 cm': _moved(lambda p, rng: p + rng.normal(0.0, 0.03, p.shape)),
    'thinned to 1/5': _thinned(0.2),
    'thinned to 1/20': _thinned(0.05),
    'uniform random points 0.5 %': _uniform(0.005),
    'uniform random points 1 %': _uniform(0.01),
    'uniform random points 2 %': _uniform(0.02),
    'uniform random points 5 %': _uniform(0.05),
    '20 stray points within 300 m': _added(lambda p, rng: p.mean(axis=0)
                                           + rng.uniform(-300.0, 300.0, (20, 3))),
}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--maps', default='synthetic_00,synthetic_08',
                    help='comma-separated synthetic suite buildings')
    ap.add_argument('--seed', type=int, default=0, help='seed of the perturbations')
    args = ap.parse_args(argv)
    cases = {c.name: c for c in build_suite('synthetic')}
    print('| building | perturbation | points | rooms found / true | room errors | IoU mean gt '
          '| ARI |')
    print('|---|---|---|---|---|---|---|')
    for name in args.maps.split(','):
        if name not in cases:
            ap.error(f'unknown building {name!r}; the synthetic suite has {", ".join(cases)}')
        scan = cases[name].load()
        original = scan.points.astype(np.float64)
        for label, perturb in PERTURBATIONS.items():
            rng = np.random.default_rng(args.seed)
            cloud, scored = perturb(original, rng)
            try:
                seg = segment_rooms(cloud)
            except SegmentationError as err:
                print(f'| {name} | {label} | {len(cloud)} | error: {err} | | | |')
                continue
            first = seg.labels[:len(original)] if len(cloud) > len(original) else seg.labels
            points = original if len(cloud) >= len(original) else original[scored]
            gt = scan.gt_labels if len(cloud) >= len(original) else scan.gt_labels[scored]
            m = evaluate_points(points, first, scan.gt_raster, scan.origin, scan.cell,
                                gt_labels=gt)
            print(f'| {name} | {label} | {len(cloud)} | {seg.n_rooms} / {m.n_gt_rooms} '
                  f'| {m.room_errors} | {m.iou_mean_gt:.1f} | {m.ari:.3f} |', flush=True)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
