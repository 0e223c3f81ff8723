#!/usr/bin/env python3
"""Room outlines, exact and simplified: corners, area change and time per map of a suite.

    .venv/bin/python bench/outlines.py [SUITE] [--maps NAMES] [--tolerances 0.09,0.18,0.36]
                                       [--repeats 3] [--jobs 2]

Segments each map of the suite with the default parameters, then traces the room map's
outlines (``core.outlines.label_polygons``, what ``Segmentation.room_outlines`` gives) exactly
and at each tolerance [m], ``--repeats`` times each. Prints a Markdown table per map: rooms,
corners of all rings, the median over the rooms of |simplified area - cell area| / cell area
in %, and the median seconds of the tracing (the segmentation not included).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import statistics
import time

import numpy as np


def _measure(job: tuple) -> dict:
    case, tolerances, repeats = job
    from room_segmentation.core import segment_rooms
    from room_segmentation.core.outlines import label_polygons, ring_area

    scan = case.load()
    seg = segment_rooms(scan.points)
    row = {'name': case.name, 'rooms': seg.n_rooms}
    exact_area = None
    for tolerance in (0.0, *tolerances):
        seconds = []
        for _ in range(repeats):
            start = time.perf_counter()        # what Segmentation.room_outlines traces
            outlines = label_polygons(seg.room_map, tolerance / seg.grid.voxel_size)
            seconds.append(time.perf_counter() - start)
        area = {room: sum(ring_area(r) for rings in pieces for r in rings)
                for room, pieces in outlines.items()}
        if exact_area is None:
            exact_area = area
        change = [abs(area[k] - exact_area[k]) / exact_area[k] for k in exact_area]
        row[tolerance] = {
            'corners': sum(len(r) for pieces in outlines.values() for rings in pieces
                           for r in rings),
            'area_pct': 100.0 * float(np.median(change)) if change else 0.0,
            'seconds': statistics.median(seconds)}
    return row


def main(argv: list[str] | None = None) -> int:
    from room_segmentation.evaluation.suites import build_suite

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('suite', nargs='?', default='rose2')
    parser.add_argument('--maps', help='comma-separated map names (default: all)')
    parser.add_argument('--tolerances', default='0.09,0.18,0.36')
    parser.add_argument('--repeats', type=int, default=3)
    parser.add_argument('--jobs', type=int, default=2)
    args = parser.parse_args(argv)
    tolerances = tuple(float(t) for t in args.tolerances.split(','))
    cases = build_suite(args.suite)
    if args.maps:
        wanted = set(args.maps.split(','))
        cases = [c for c in cases if c.name in wanted]
    jobs = [(case, tolerances, args.repeats) for case in cases]
    with mp.get_context('spawn').Pool(args.jobs, maxtasksperchild=1) as pool:
        rows = pool.map(_measure, jobs)
    header = '| map | rooms | corners exact | ' + ' | '.join(
        f'corners / area change % / s at {t:g} m' for t in tolerances) + ' | s exact |'
    print(header)
    print('|' + '---|' * (4 + len(tolerances)))
    for row in rows:
        cells = [f"{row[t]['corners']} / {row[t]['area_pct']:.2f} / {row[t]['seconds']:.3f}"
                 for t in tolerances]
        print(f"| {row['name']} | {row['rooms']} | {row[0.0]['corners']} | "
              + ' | '.join(cells) + f" | {row[0.0]['seconds']:.3f} |")
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
