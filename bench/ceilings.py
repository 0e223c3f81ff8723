#!/usr/bin/env python3
"""Print the merge and fill ceilings of benchmark runs next to what they measured.

    .venv/bin/python bench/ceilings.py [--room-map] [docs/benchmark] [SUBFOLDER ...]

Reads ``<folder>/<suite>.json`` (the default runs) and ``<folder>/<subfolder>/<suite>-*.json``
(default subfolder ``seeds``: other scan draws), and prints per suite and draw the recall micro
and IoU mean gt the run measured, and the same two once the segments are merged as the ground
truth would merge them (``merged``) and once the unlabelled ground-truth floor is filled too
(``+ filled``); see ``merge_segments_by_ground_truth`` and ``fill_unlabelled_by_ground_truth``
in ``room_segmentation/evaluation/metrics.py``. Runs written before the ceilings existed are
skipped. What the ceilings still miss lies in segments that cross a ground-truth boundary:
only a segmentation with other boundaries recovers it.

With ``--room-map`` it prints instead the room errors, recall and IoU of the point labels next
to those of the 2D room map itself and of the room-id answers (the room map with
``query_tolerance``), as recorded in the per-stage tables since commit 357c5a6.
"""

from __future__ import annotations

import json
from pathlib import Path
import sys

from phase import spread

COLUMNS = (('recall_micro', 'recall'), ('iou_mean_gt', 'IoU'),
           ('merge_recall', 'recall merged'), ('merge_iou', 'IoU merged'),
           ('fill_recall', 'recall merged + filled'), ('fill_iou', 'IoU merged + filled'))
ROOM_MAP_COLUMNS = (('room_errors', 'room errors'), ('recall_micro', 'recall'),
                    ('iou_mean_gt', 'IoU'), ('map_errors', 'room map errors'),
                    ('map_recall', 'room map recall'), ('map_iou', 'room map IoU'),
                    ('query_errors', 'answers room errors'), ('query_recall', 'answers recall'),
                    ('query_iou', 'answers IoU'))


def _row(suite: str, draw: str, values) -> str:
    """One Markdown row; figures to 0.1."""
    return f'| {suite} | {draw} | ' + ' | '.join(f'{v:.1f}' for v in values) + ' |'


def main(*args: str) -> int:
    columns = ROOM_MAP_COLUMNS if '--room-map' in args else COLUMNS
    args = tuple(a for a in args if a != '--room-map')
    folder, subfolders = (args[0], args[1:]) if args else ('docs/benchmark', ())
    root = Path(folder)
    runs = sorted(root.glob('*.json')) + sorted(
        p for sub in (subfolders or ('seeds',)) for p in (root / sub).glob('*.json'))
    groups: dict[str, list[dict]] = {}
    for path in runs:
        data = json.loads(path.read_text())
        summary = data.get('summary', {})
        if any(key not in summary for key, _ in columns):
            continue
        if path.parent == root and '-' in path.stem:
            continue                     # the ablation and paper runs: other parameters
        groups.setdefault(path.stem.split('-')[0], []).append(data)
    if not groups:
        print(f'no run with these columns in {root}', file=sys.stderr)
        return 1
    print('| suite | scan draw | ' + ' | '.join(name for _, name in columns) + ' |')
    print('|' + '---|' * (2 + len(columns)))
    for suite, group in sorted(groups.items()):
        group.sort(key=lambda d: d.get('scan_seed', 0))
        rows = [[d['summary'][key] for key, _ in columns] for d in group]
        for d, values in zip(group, rows):
            print(_row(suite, str(d.get('scan_seed', 0)), values))
        if len(rows) > 1:
            for label, values in spread(rows):
                print(_row(suite, label, values))
    return 0


if __name__ == '__main__':
    sys.exit(main(*sys.argv[1:]))
