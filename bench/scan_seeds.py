#!/usr/bin/env python3
"""Print the scan-sampling table: each suite's figures over several random draws of its scans.

    .venv/bin/python bench/scan_seeds.py [docs/benchmark]

Reads ``<folder>/<suite>.json`` (the default run, scan draw 0) and
``<folder>/seeds/<suite>-*.json`` (the same suite with ``--scan-seed K``: the same buildings
and ground truth, the same parameters, other tripod choices, rays and range noise), and prints
per suite one row per draw plus the mean, the minimum and the maximum. The spread is how much
of a difference between two runs the sampling of the scan alone explains; the default draw is
one sample of it.
"""

from __future__ import annotations

import json
from pathlib import Path
import statistics
import sys

from phase import METRICS


def _row(suite: str, draw: str, values: list[float]) -> str:
    cells = [f'{v:g}' if isinstance(v, int) else f'{v:.1f}' for v in values]
    return f'| {suite} | {draw} | ' + ' | '.join(cells) + ' |'


def main(folder: str = 'docs/benchmark') -> int:
    root = Path(folder)
    suites = sorted({p.stem.split('-')[0] for p in (root / 'seeds').glob('*.json')})
    if not suites:
        print(f'no runs with --scan-seed in {root / "seeds"}', file=sys.stderr)
        return 1
    print('| suite | scan draw | ' + ' | '.join(name for _, name in METRICS) + ' |')
    print('|' + '---|' * (2 + len(METRICS)))
    for suite in suites:
        runs = [root / f'{suite}.json'] + sorted((root / 'seeds').glob(f'{suite}-*.json'))
        data = [json.loads(p.read_text()) for p in runs if p.is_file()]
        data.sort(key=lambda d: d.get('scan_seed', 0))
        rows = [[d['summary'][key] for key, _ in METRICS] for d in data]
        for d, values in zip(data, rows):
            print(_row(suite, str(d.get('scan_seed', 0)), values))
        if len(rows) < 2:
            continue
        for label, fn in (('mean', statistics.fmean), ('min', min), ('max', max)):
            print(_row(suite, f'**{label}** of {len(rows)}', [fn(col) for col in zip(*rows)]))
    return 0


if __name__ == '__main__':
    sys.exit(main(*sys.argv[1:2]))
