#!/usr/bin/env python3
"""Whether a change of parameters changes the busy voxels of §3.1, cloud by cloud.

    .venv/bin/python bench/busy_diff.py --other NAME=VALUE [--other ...] [--suite synthetic]
        [--maps a,b,...] [--data DIR] [--param NAME=VALUE ...] [--scan-seed K]
        [--density POINTS_PER_M2] [--perturb TEXT ...] [--setups robot05,...] [--summary]

Every later stage of ``segment_rooms`` reads the busy voxels (and the points), so a parameter
of the occupancy, the vertical morphology or the open wall tops that leaves them identical on
a cloud leaves its whole segmentation identical. This script builds them for each cloud (as
``bench/gates.py`` does: as scanned, each ``--perturb``, each ``--setups`` upright and on its
side; ``--scan-seed`` and ``--density`` draw the suite's scans as ``room-segmentation
benchmark`` does) with the parameters of ``--param`` and again with ``--other`` applied on
top, and prints per cloud whether they are identical and how many voxels differ. The clouds
that differ are the only ones whose figures can move; the others need no new run. One run
each (no time is measured).
"""

from __future__ import annotations

import argparse

from _cases import add_case_arguments, chosen_cases
from gates import add_cloud_arguments, chosen_clouds, cloud_makers, whole_cloud_busy
import numpy as np

from room_segmentation.evaluation.commands import _params


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_case_arguments(ap, 'synthetic', None)
    add_cloud_arguments(ap)
    ap.add_argument('--other', action='append', required=True, metavar='NAME=VALUE',
                    help='the parameter change to compare with; repeatable')
    ap.add_argument('--scan-seed', type=int, default=0, help='scan draw of the suite (0)')
    ap.add_argument('--density', type=float, default=None,
                    help='points per m2 of the scans of the map suites (default: as in the suite)')
    ap.add_argument('--summary', action='store_true', help='print the counts only')
    args = ap.parse_args(argv)
    params, cases = chosen_cases(ap, args, scan_seed=args.scan_seed, map_density=args.density)
    other = _params(argparse.Namespace(config=args.config, param=args.param + args.other))
    names, setups = chosen_clouds(ap, args)
    same = differ = 0
    if not args.summary:
        print('| case | cloud | busy voxels | voxels that differ | identical |')
        print('|---|---|---|---|---|')
    for case in cases:
        for label, make in cloud_makers(case, args.suite, names, setups):
            cloud = make()
            try:
                busy = whole_cloud_busy(cloud, params).busy
                changed = whole_cloud_busy(cloud, other).busy
            except ValueError as err:           # e.g. an empty main body
                print(f'| {case.name} | {label} | error: {err} | | |')
                continue
            equal = busy.shape == changed.shape and np.array_equal(busy, changed)
            same += equal
            differ += not equal
            if not args.summary:
                n = int((busy != changed).sum()) if busy.shape == changed.shape else -1
                print(f'| {case.name} | {label} | {int(busy.sum())} | {n} '
                      f'| {"yes" if equal else "no"} |', flush=True)
    print(f'\n{same + differ} clouds: {same} identical, {differ} differ '
          f'({", ".join(args.other)} against {", ".join(args.param) or "the defaults"})')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
