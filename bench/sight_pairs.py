#!/usr/bin/env python3
"""How narrow the line between two candidate rooms joined by the line-of-sight test gets.

    .venv/bin/python bench/sight_pairs.py [--suite rose2] [--maps a,b,...] [--data DIR]
        [--config PARAMS.yaml] [--param sight_narrowing_ratio=0]

Runs ``segment_rooms`` on the suite's scans and records every pair of candidates that the
line-of-sight test of the persistence clustering joins (docs/method.md), with the lowest
uncapped PF of the interior cells on the line between their most open cells over the lower of
their two peaks (what ``sight_narrowing_ratio`` compares), and the ground-truth room under each
end. Prints the ratios of the pairs inside one room, of the pairs of two rooms and of the pairs
with an end in no room: the figures behind the default of ``sight_narrowing_ratio``
(docs/evaluation.md). With the default parameters the narrowing test already drops pairs, so
the figures of docs/ were taken with ``--param sight_narrowing_ratio=0``.

This is a diagnostic: it wraps the private ``_close_pairs`` of the merge-tree module to see
its decisions, and measures no time.
"""

from __future__ import annotations

import argparse

import numpy as np

from room_segmentation.core import merge_tree, segment_rooms
from room_segmentation.evaluation.commands import _params
from room_segmentation.evaluation.suites import build_suite


def _recorder(pairs: list):
    original = merge_tree._close_pairs

    def close_pairs(feat, units, a, b, params, raw_pf=None):
        close = original(feat, units, a, b, params, raw_pf)
        if raw_pf is None or not close.any():
            return close
        sight = np.asarray([u[3] for u in units], dtype=np.int64)
        a, b = sight[a[close]], sight[b[close]]
        ratio = merge_tree._narrowest_between(feat, raw_pf, a, b) / np.minimum(raw_pf[a],
                                                                               raw_pf[b])
        pairs.extend(zip(map(tuple, feat.cells[a]), map(tuple, feat.cells[b]), ratio))
        return close

    return original, close_pairs


def _room_at(scan, grid, cell) -> int:
    xy = grid.origin[:2] + (np.asarray(cell) + 0.5) * grid.voxel_size
    ij = np.floor((xy - scan.origin) / scan.cell).astype(int)
    ij = np.clip(ij, 0, np.asarray(scan.gt_raster.shape) - 1)
    return int(scan.gt_raster[tuple(ij)])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--suite', default='rose2')
    ap.add_argument('--maps', default='', help='comma-separated case names (default: all)')
    ap.add_argument('--data', default=None)
    ap.add_argument('--config', default=None, help='parameters YAML (default: the defaults)')
    ap.add_argument('--param', action='append', default=[], metavar='NAME=VALUE')
    args = ap.parse_args(argv)
    params = _params(args)                          # as `room-segmentation benchmark` reads them
    wanted = [m for m in args.maps.split(',') if m]    # exact names (the CLI matches prefixes)
    cases = [c for c in build_suite(args.suite, args.data) if not wanted or c.name in wanted]
    kinds: dict[str, list[float]] = {'one room': [], 'two rooms': [], 'an end in no room': []}
    pairs: list = []
    original, recording = _recorder(pairs)
    merge_tree._close_pairs = recording
    try:
        for case in cases:
            scan = case.load()
            pairs.clear()
            grid = segment_rooms(scan.points, params).grid
            unique = {(a, b): r for a, b, r in pairs}          # a pair is asked again and again
            for (a, b), ratio in unique.items():
                ra, rb = _room_at(scan, grid, a), _room_at(scan, grid, b)
                kind = ('an end in no room' if min(ra, rb) < 0 else
                        'one room' if ra == rb else 'two rooms')
                kinds[kind].append(float(ratio))
            print(f'{case.name}: {len(unique)} pairs joined by sight', flush=True)
    finally:
        merge_tree._close_pairs = original
    print('| pairs | count | narrowest / lower peak (sorted) |')
    print('|---|---|---|')
    for kind, ratios in kinds.items():
        shown = ', '.join(f'{r:.2f}' for r in sorted(ratios))
        print(f'| {kind} | {len(ratios)} | {shown} |')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
