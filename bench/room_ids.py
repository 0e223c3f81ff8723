#!/usr/bin/env python3
"""Room ids across the updates of a growing map: fresh numbering against carried ids.

    .venv/bin/python bench/room_ids.py [--jobs 2] [--steps 0.4,0.6,0.8,1.0] [--from-east]
    .venv/bin/python bench/room_ids.py --rescan [--jobs 2]

Each synthetic building is "mapped" in steps: its points with x below that share of its x
extent, then more, up to all of them (a SLAM map that grows along the building); with
``--from-east`` the map grows from the other end (x above). Each step is
segmented (default parameters) and numbered twice: afresh (as the pipeline numbers it) and
with the ids carried over from the step before (``core.room_ids.carry_room_ids``, what the
node's ``stable_room_ids`` does). A ground-truth room counts between two steps when it lies
wholly in the earlier one (99 % of its points) and has its own id there (no other such room
has most of its points under that id); it keeps its id when most of its points carry the same
id in the later step. Prints the kept / counted rooms per building and over the suite.

``--rescan`` instead scans each building twice (scan draws 0 and 1, the same building and
frame: a survey repeated) and numbers the second scan afresh or from the first scan's labelled
points (``core.room_ids.LabelledCloud``, what ``segment --ids-from`` reads); a room counts when
it has its own id in the first scan.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp

import numpy as np


def _ids_of_rooms(labels: np.ndarray, gt: np.ndarray) -> dict[int, int]:
    out = {}
    for g in np.unique(gt[gt >= 0]):
        mine = labels[(gt == g) & (labels >= 0)]
        if len(mine):
            out[int(g)] = int(np.bincount(mine).argmax())
    return out


def _measure(job: tuple) -> dict:
    name, steps, from_east = job
    from room_segmentation.core import SegmentationError, carry_room_ids, segment_storeys
    from room_segmentation.evaluation.suites import build_suite

    case = next(c for c in build_suite('synthetic') if c.name == name)
    scan = case.load()
    x = -scan.points[:, 0] if from_east else scan.points[:, 0]
    lo, hi = float(x.min()), float(x.max())
    previous = None
    kept = {'fresh': 0, 'carried': 0}
    counted = 0
    last_ids = None
    for share in steps:
        part = x <= lo + share * (hi - lo) + 1e-9
        try:
            fresh = segment_storeys(scan.points[part])
        except SegmentationError:
            continue
        carried = carry_room_ids(previous, fresh)
        gt = np.full(len(x), -1)
        gt[part] = scan.gt_labels[part]
        full = {k: np.full(len(x), -1, dtype=np.int64) for k in kept}
        full['fresh'][part], full['carried'][part] = fresh.labels, carried.labels
        ids = {k: _ids_of_rooms(v, gt) for k, v in full.items()}
        if last_ids is not None:
            before_part, before = last_ids
            inside = [g for g in before['fresh']
                      if (before_part[scan.gt_labels == g]).mean() > 0.99]
            for g in inside:
                own = all(list(before[k].values()).count(before[k][g]) == 1 for k in kept)
                if not own or g not in ids['fresh']:
                    continue
                counted += 1
                for k in kept:
                    kept[k] += int(ids[k].get(g) == before[k][g])
        last_ids = (part, ids)
        previous = carried
    return {'name': name, 'counted': counted, **kept}


def _rescan(job: tuple) -> dict:
    name = job[0]
    from room_segmentation.core import carry_room_ids, segment_storeys
    from room_segmentation.core.room_ids import LabelledCloud
    from room_segmentation.evaluation.suites import build_suite

    scans = [next(c for c in build_suite('synthetic', scan_seed=k) if c.name == name).load()
             for k in (0, 1)]
    first = segment_storeys(scans[0].points)
    fresh = segment_storeys(scans[1].points)
    carried = carry_room_ids(LabelledCloud(scans[0].points, first.labels), fresh)
    before = _ids_of_rooms(first.labels, scans[0].gt_labels)
    own = [g for g in before if list(before.values()).count(before[g]) == 1]
    after = {k: _ids_of_rooms(v.labels, scans[1].gt_labels)
             for k, v in (('fresh', fresh), ('carried', carried))}
    return {'name': name, 'counted': len(own),
            **{k: sum(after[k].get(g) == before[g] for g in own) for k in after}}


def main(argv: list[str] | None = None) -> int:
    from room_segmentation.evaluation.suites import SYNTHETIC_BUILDINGS

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--jobs', type=int, default=2)
    ap.add_argument('--steps', default='0.4,0.6,0.8,1.0',
                    help='shares of the x extent mapped at each step')
    ap.add_argument('--from-east', action='store_true', help='grow the map from the high-x end')
    ap.add_argument('--rescan', action='store_true',
                    help='a second scan of each building numbered from the first')
    args = ap.parse_args(argv)
    steps = [float(v) for v in args.steps.split(',') if v]
    jobs = [(f'synthetic_{k:02d}', steps, args.from_east)
            for k in range(len(SYNTHETIC_BUILDINGS))]
    with mp.get_context('spawn').Pool(max(1, args.jobs)) as pool:
        rows = pool.map(_rescan if args.rescan else _measure, jobs)
    print('| building | rooms counted | ids kept, fresh numbering | ids kept, carried |')
    print('|---|---|---|---|')
    for r in rows:
        print(f"| {r['name']} | {r['counted']} | {r['fresh']} | {r['carried']} |")
    total = {k: sum(r[k] for r in rows) for k in ('counted', 'fresh', 'carried')}
    print(f"| **all** | {total['counted']} | {total['fresh']} | {total['carried']} |")
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
