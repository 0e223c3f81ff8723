#!/usr/bin/env python3
"""Print the grid-phase table: each suite's figures at the default phase and shifted ones.

    .venv/bin/python bench/phase.py [docs/benchmark]

Reads ``<folder>/<suite>.json`` (the default run) and ``<folder>/phase/<suite>-*.json`` (the
same suite with ``--shift DX,DY,DZ``: every scan and its ground truth moved by a fraction of a
voxel), and prints per suite one row per run plus the mean, the minimum and the maximum. The
spread is how much of a difference between two runs the 0.18 m voxel grid alone can explain.
"""

from __future__ import annotations

import json
from pathlib import Path
import statistics
import sys

METRICS = (('room_error_rate_pooled', 'room error rate %'), ('precision_micro', 'precision micro'),
           ('recall_micro', 'recall micro'), ('iou_mean_gt', 'IoU mean gt'))


def _shift_of(data: dict) -> str:
    command = data.get('command', '')
    if '--shift' not in command:
        return '0, 0, 0 (default)'
    return command.split('--shift', 1)[1].split()[0].strip('=').replace(',', ', ')


def main(folder: str = 'docs/benchmark') -> int:
    root = Path(folder)
    suites = sorted({p.stem.split('-')[0] for p in (root / 'phase').glob('*.json')})
    if not suites:
        print(f'no shifted runs in {root / "phase"}', file=sys.stderr)
        return 1
    print('| suite | shift [m] | ' + ' | '.join(name for _, name in METRICS) + ' |')
    print('|' + '---|' * (2 + len(METRICS)))
    for suite in suites:
        runs = [root / f'{suite}.json'] + sorted((root / 'phase').glob(f'{suite}-*.json'))
        data = [json.loads(p.read_text()) for p in runs if p.is_file()]
        for d in data:
            s = d['summary']
            print(f'| {suite} | {_shift_of(d)} | '
                  + ' | '.join(f'{s[key]:.1f}' for key, _ in METRICS) + ' |')
        for label, fn in (('mean', statistics.fmean), ('min', min), ('max', max)):
            print(f'| {suite} | **{label}** of {len(data)} | '
                  + ' | '.join(f'{fn([d["summary"][key] for d in data]):.1f}'
                               for key, _ in METRICS) + ' |')
    return 0


if __name__ == '__main__':
    sys.exit(main(*sys.argv[1:2]))
