#!/usr/bin/env python3
"""Quality of segment_rooms on perturbed copies of simulated buildings (a table for docs/).

    .venv/bin/python bench/robustness.py [--suite synthetic] [--maps synthetic_00,synthetic_08]
        [--seed 0] [--data DIR]
        [--only TEXT] [--param NAME=VALUE] [--points N]

Each building of the synthetic suite (seeded ray-cast scan with ground truth) is segmented as
it is and after one perturbation at a time: a georeferenced frame, a turn about z, a tilt,
Gaussian range noise, thinning, uniform random points in the bounding box, stray points far
away, the floor or the ceiling left out (a map whose ground was removed, a map cropped at 2 m),
the cloud on its side (a y-up cloud read as z-up).
The figures are those of the benchmark (docs/evaluation.md), computed on the original
points, so a perturbation that moves points is judged where the points belong; added points are
not scored. The last column scores the room map as ``rooms/get_room_id`` answers it
(``Segmentation.room_map_within(0.3)`` read at the ground-truth cells, as in the benchmark's
per-stage table) for the clouds that stay in the scan's frame (points moved by less than 0.1
m); a cloud of walls alone has points on its walls only, so its point labels cover little of
the floor and this column says more of it. Default parameters unless ``--param`` changes one
(e.g. ``noise_lone_share=0``, the run without the noise filter); ``--only`` keeps the
perturbations whose name holds the text;
``--points`` scans the synthetic buildings with that many points instead of the suite's 300 000;
``--suite rose2`` or ``ipa`` perturbs the scans of the extruded maps instead.
One run each (the quality figures are deterministic; no time is measured).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

from _cases import add_case_arguments, chosen_cases
import numpy as np

from room_segmentation.core import SegmentationError, segment_rooms
from room_segmentation.evaluation.metrics import evaluate_points, floor_metrics, sample_cell_map

Perturbation = Callable[[np.ndarray, np.random.Generator], tuple[np.ndarray, np.ndarray]]
"""(points, rng) -> (cloud, source): the perturbed cloud and, per row of it, the index of the
original point it comes from (-1 for an added point)."""


def _rotation(axis: int, degrees: float) -> np.ndarray:
    a = np.deg2rad(degrees)
    c, s = np.cos(a), np.sin(a)
    i, j = [k for k in range(3) if k != axis]
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


def _moved(f):
    """A perturbation that moves every point (all points scored)."""
    return lambda p, rng: (f(p, rng), np.arange(len(p)))


def _about_centre(r: np.ndarray):
    return _moved(lambda p, rng: (p - p.mean(axis=0)) @ r.T + p.mean(axis=0))


def _added(make):
    """A perturbation that appends points (only the original ones scored)."""
    def apply(p, rng):
        extra = make(p, rng)
        return np.vstack([p, extra]), np.r_[np.arange(len(p)), np.full(len(extra), -1)]
    return apply


def _uniform(share: float):
    return _added(lambda p, rng: rng.uniform(p.min(axis=0), p.max(axis=0),
                                             (int(share * len(p)), 3)))


def _thinned(keep: float):
    def apply(p, rng):
        index = np.flatnonzero(rng.random(len(p)) < keep)
        return p[index], index
    return apply


def _thinned_noisy(keep: float, share: float):
    """Thinned, then uniform random points in the bounding box (a sparse noisy scan)."""
    def apply(p, rng):
        cloud, index = _thinned(keep)(p, rng)
        extra = rng.uniform(p.min(axis=0), p.max(axis=0), (int(share * len(cloud)), 3))
        return np.vstack([cloud, extra]), np.r_[index, np.full(len(extra), -1)]
    return apply


def _kept(rule):
    """A perturbation that leaves out the points ``rule`` rejects (the rest scored)."""
    def apply(p, rng):
        index = np.flatnonzero(rule(p))
        return p[index], index
    return apply


def _then(first: Perturbation, second: Perturbation) -> Perturbation:
    """``first``, then ``second`` on its result."""
    def apply(p, rng):
        cloud, index = first(p, rng)
        cloud, inner = second(cloud, rng)
        return cloud, np.where(inner >= 0, index[np.maximum(inner, 0)], -1)
    return apply


def _floor(p: np.ndarray) -> float:
    return float(np.percentile(p[:, 2], 1.0))


_FLOORLESS = _kept(lambda p: p[:, 2] > _floor(p) + 0.1)
_CROPPED = _kept(lambda p: p[:, 2] < _floor(p) + 2.0)
# both at once, from the floor of the cloud as scanned (the floorless cloud's 1st percentile
# lies about 0.1 m higher)
_WALLS_ONLY = _kept(lambda p: np.abs(p[:, 2] - (_floor(p) + 1.05)) < 0.95)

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
    'uniform random points 10 %': _uniform(0.1),
    'uniform random points 20 %': _uniform(0.2),
    'thinned to 1/5, then 5 % uniform random points': _thinned_noisy(0.2, 0.05),
    '20 stray points within 300 m': _added(lambda p, rng: p.mean(axis=0)
                                           + rng.uniform(-300.0, 300.0, (20, 3))),
    'no floor (points within 0.1 m of it left out)': _FLOORLESS,
    'no floor, tilted 5 deg': _then(_FLOORLESS, _about_centre(_rotation(0, 5.0))),
    'no floor, thinned to 1/5': _then(_FLOORLESS, _thinned(0.2)),
    'no ceiling (cropped 2 m above the floor)': _CROPPED,
    'no floor, no ceiling (walls only)': _WALLS_ONLY,
    'walls only, thinned to 1/5': _then(_WALLS_ONLY, _thinned(0.2)),
    'walls only, 5 % uniform random points': _then(_WALLS_ONLY, _uniform(0.05)),
    'on its side (y up, read as z up)': _moved(lambda p, rng: p[:, [0, 2, 1]]),
}


def _room_map_score(seg, scan, kept: np.ndarray, where: np.ndarray) -> str:
    """'errors, IoU' of the room-id answers (0.3 m), or '-' for a cloud moved off the frame."""
    if len(kept) == 0 or np.abs(kept - where).max() >= 0.1:
        return '-'
    answers = sample_cell_map(seg.room_map_within(0.3), seg.grid.origin[:2], seg.grid.voxel_size,
                              scan.gt_raster.shape, scan.origin, scan.cell)
    m = floor_metrics(scan.gt_raster, answers)
    return f'{m.room_errors}, {m.iou_mean_gt:.1f}'


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_case_arguments(ap, 'synthetic', 'synthetic_00,synthetic_08')
    ap.add_argument('--seed', type=int, default=0, help='seed of the perturbations')
    ap.add_argument('--only', default='', help='run the perturbations whose name holds this')
    ap.add_argument('--points', type=int, default=300_000, help='points per building scan')
    args = ap.parse_args(argv)
    params, cases = chosen_cases(ap, args, n_points=args.points)
    print('| building | perturbation | points | rooms found / true | room errors | IoU mean gt '
          '| ARI | room-id answers: room errors, IoU |')
    print('|---|---|---|---|---|---|---|---|')
    for case in cases:
        name = case.name
        scan = case.load()
        original = scan.points.astype(np.float64)
        for label, perturb in PERTURBATIONS.items():
            if args.only not in label:
                continue
            rng = np.random.default_rng(args.seed)
            cloud, source = perturb(original, rng)
            try:
                seg = segment_rooms(cloud, params)
            except SegmentationError as err:
                print(f'| {name} | {label} | {len(cloud)} | error: {err} | | | | |')
                continue
            rows = source >= 0                    # scored where the points belong
            m = evaluate_points(original[source[rows]], seg.labels[rows], scan.gt_raster,
                                scan.origin, scan.cell, gt_labels=scan.gt_labels[source[rows]])
            print(f'| {name} | {label} | {len(cloud)} | {seg.n_rooms} / {m.n_gt_rooms} '
                  f'| {m.room_errors} | {m.iou_mean_gt:.1f} | {m.ari:.3f} '
                  f'| {_room_map_score(seg, scan, cloud[rows], original[source[rows]])} |',
                  flush=True)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
