#!/usr/bin/env python3
"""Print the merge and fill ceilings of benchmark runs next to what they measured.

    .venv/bin/python bench/ceilings.py [docs/benchmark] [SUBFOLDER ...]

Reads ``<folder>/<suite>.json`` (the default runs) and ``<folder>/<subfolder>/<suite>-*.json``
(default subfolder ``seeds``: other scan draws), and prints per suite and draw the recall micro
and IoU mean gt the run measured, and the same two once the segments are merged as the ground
truth would merge them (``merged``) and once the unlabelled ground-truth floor is filled too
(``+ filled``); see ``merge_segments_by_ground_truth`` and ``fill_unlabelled_by_ground_truth``
in ``room_segmentation/evaluation/metrics.py``. Runs written before the ceilings existed are
skipped. What the ceilings still miss lies in segments that cross a ground-truth boundary:
only a segmentation with other boundaries recovers it.
"""

from __future__ import annotations

import json
from pathlib import Path
import sys

from phase import spread

COLUMNS = (('recall_micro', 'recall'), ('iou_mean_gt', 'IoU'),
           ('merge_recall', 'recall merged'), ('merge_iou', 'IoU merged'),
           ('fill_recall', 'recall merged + filled'), ('fill_iou', 'IoU merged + filled'))


def _row(suite: str, draw: str, values) -> str:
    return f'| {suite} | {draw} | ' + ' | '.join(f'{v:.1f}' for v in values) + ' |'


def main(folder: str = 'docs/benchmark', *subfolders: str) -> int:
    root = Path(folder)
    runs = sorted(root.glob('*.json')) + sorted(
        p for sub in (subfolders or ('seeds',)) for p in (root / sub).glob('*.json'))
    groups: dict[str, list[dict]] = {}
    for path in runs:
        data = json.loads(path.read_text())
        summary = data.get('summary', {})
        if any(key not in summary for key, _ in COLUMNS):
            continue
        if path.parent == root and '-' in path.stem:
            continue                     # the ablation and paper runs: other parameters
        groups.setdefault(path.stem.split('-')[0], []).append(data)
    if not groups:
        print(f'no run with ceilings in {root}', file=sys.stderr)
        return 1
    print('| suite | scan draw | ' + ' | '.join(name for _, name in COLUMNS) + ' |')
    print('|' + '---|' * (2 + len(COLUMNS)))
    for suite, group in sorted(groups.items()):
        group.sort(key=lambda d: d.get('scan_seed', 0))
        rows = [[d['summary'][key] for key, _ in COLUMNS] for d in group]
        for d, values in zip(group, rows):
            print(_row(suite, str(d.get('scan_seed', 0)), values))
        if len(rows) > 1:
            for label, values in spread(rows):
                print(_row(suite, label, values))
    return 0


if __name__ == '__main__':
    sys.exit(main(*sys.argv[1:]))
