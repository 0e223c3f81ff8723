#!/usr/bin/env python3
"""Print the scan-sampling table: each suite's figures over several random draws of its scans.

    .venv/bin/python bench/scan_seeds.py [docs/benchmark] [SUBFOLDER ...]

Reads ``<folder>/<suite>.json`` (the default run, scan draw 0) and
``<folder>/<subfolder>/<suite>-*.json`` for each SUBFOLDER (default ``seeds``: the same suite
with ``--scan-seed K``, i.e. the same buildings and ground truth, the same parameters, other
tripod choices, rays and range noise; ``density``: runs with ``--map-density``), and prints
per suite and scan density one row per draw plus the mean, the minimum and the maximum. The
spread is how much of a difference between two runs the sampling of the scan alone explains;
the default draw is one sample of it.
"""

from __future__ import annotations

import json
from pathlib import Path
import sys

from phase import METRICS, spread

DEFAULT_DENSITY = 'default'
"""Density column of runs without ``--map-density`` (1200 per m2 on the maps)."""


def _row(suite: str, density: str, draw: str, values: list[float]) -> str:
    cells = [f'{v:g}' if isinstance(v, int) else f'{v:.1f}' for v in values]
    return f'| {suite} | {density} | {draw} | ' + ' | '.join(cells) + ' |'


def _density_of(data: dict) -> str:
    value = data.get('map_density')
    return DEFAULT_DENSITY if value is None else f'{value:g}'


def main(folder: str = 'docs/benchmark', *subfolders: str) -> int:
    root = Path(folder)
    extra = sorted(p for sub in (subfolders or ('seeds',)) for p in (root / sub).glob('*.json'))
    suites = sorted({p.stem.split('-')[0] for p in extra})
    if not suites:
        print(f'no runs in {", ".join(str(root / s) for s in subfolders or ("seeds",))}',
              file=sys.stderr)
        return 1
    print('| suite | points per m2 | scan draw | ' + ' | '.join(name for _, name in METRICS)
          + ' |')
    print('|' + '---|' * (3 + len(METRICS)))
    for suite in suites:
        runs = [root / f'{suite}.json'] + [p for p in extra if p.stem.split('-')[0] == suite]
        data = [json.loads(p.read_text()) for p in runs if p.is_file()]
        groups: dict[str, list[dict]] = {}
        for d in sorted(data, key=lambda d: (d.get('map_density') or 0, d.get('scan_seed', 0))):
            groups.setdefault(_density_of(d), []).append(d)
        for density, group in groups.items():
            rows = [[d['summary'][key] for key, _ in METRICS] for d in group]
            for d, values in zip(group, rows):
                print(_row(suite, density, str(d.get('scan_seed', 0)), values))
            if len(rows) < 2:
                continue
            for label, values in spread(rows):
                print(_row(suite, density, label, values))
    return 0


if __name__ == '__main__':
    sys.exit(main(*sys.argv[1:]))
