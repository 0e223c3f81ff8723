#!/usr/bin/env python3
"""Print the grid-phase table: each suite's figures at the default phase and shifted ones.

    .venv/bin/python bench/phase.py [docs/benchmark]

Reads ``<folder>/<suite>.json`` (the default run) and ``<folder>/phase/<suite>-*.json`` (the
same suite with ``--shift DX,DY,DZ``: every scan and its ground truth moved by a fraction of a
voxel, with ``grid_phase`` walls or origin), and prints per suite one row per run plus, per
``grid_phase``, the mean, the minimum and the maximum.  With ``grid_phase=origin`` the spread is
how much of a difference between two runs the position of the 0.18 m voxel grid alone explains;
with the default (walls) the shifted run should repeat the default's figures.
"""

from __future__ import annotations

import json
from pathlib import Path
import statistics
import sys

METRICS = (('room_errors', 'room errors'), ('room_error_rate_pooled', 'room error rate %'),
           ('precision_micro', 'precision micro'), ('recall_micro', 'recall micro'),
           ('iou_mean_gt', 'IoU mean gt'))


def spread(rows: list[list[float]]) -> list[tuple[str, list[float]]]:
    """The mean, the minimum and the maximum of each column, as (table label, figures).

    ``rows`` holds one list of figures per run.
    """
    return [(f'**{label}** of {len(rows)}', [fn(col) for col in zip(*rows)])
            for label, fn in (('mean', statistics.fmean), ('min', min), ('max', max))]


def _shift_of(data: dict) -> str:
    return ', '.join(f'{v:g}' for v in data.get('shift', (0.0, 0.0, 0.0)))


def _row(suite: str, phase: str, shift: str, values: list[float]) -> str:
    cells = [f'{v:g}' if isinstance(v, int) else f'{v:.1f}' for v in values]
    return f'| {suite} | {phase} | {shift} | ' + ' | '.join(cells) + ' |'


def main(folder: str = 'docs/benchmark') -> int:
    root = Path(folder)
    suites = sorted({p.stem.split('-')[0] for p in (root / 'phase').glob('*.json')})
    if not suites:
        print(f'no shifted runs in {root / "phase"}', file=sys.stderr)
        return 1
    print('| suite | grid_phase | shift [m] | ' + ' | '.join(name for _, name in METRICS) + ' |')
    print('|' + '---|' * (3 + len(METRICS)))
    for suite in suites:
        runs = [root / f'{suite}.json'] + sorted((root / 'phase').glob(f'{suite}-*.json'))
        data = [json.loads(p.read_text()) for p in runs if p.is_file()]
        data.sort(key=lambda d: (d.get('params', {}).get('grid_phase', 'walls') != 'walls',
                                 tuple(d.get('shift', (0.0, 0.0, 0.0)))))
        by_phase: dict[str, list[dict]] = {}
        for d in data:
            phase = d.get('params', {}).get('grid_phase', 'walls')
            by_phase.setdefault(phase, []).append(d)
            print(_row(suite, phase, _shift_of(d), [d['summary'][key] for key, _ in METRICS]))
        for phase, group in by_phase.items():
            if len(group) < 2:
                continue
            rows = [[d['summary'][key] for key, _ in METRICS] for d in group]
            for label, values in spread(rows):
                print(_row(suite, phase, label, values))
    return 0


if __name__ == '__main__':
    sys.exit(main(*sys.argv[1:2]))
