#!/usr/bin/env python3
"""Print one Markdown table of every benchmark run stored in a folder (default docs/benchmark).

    .venv/bin/python bench/summarize.py [docs/benchmark]

One row per ``<suite>[-<tag>].json`` written by ``room-segmentation benchmark``: the suite, the
variant (tag), the pooled room error rate, the means of precision / recall (micro) and IoU over the
maps, the ARI, rooms found vs true, the median seconds per map and the largest peak memory.
"""

from __future__ import annotations

import json
from pathlib import Path
import sys


def _f(v, digits=1):
    return '-' if v is None else (f'{v:.{digits}f}' if isinstance(v, float) else str(v))


def main(folder: str = 'docs/benchmark') -> int:
    rows = []
    runs = [(json.loads(p.read_text()), p) for p in Path(folder).glob('*.json')]
    runs.sort(key=lambda run: (run[0]['suite'], bool(run[0].get('tag')), run[0].get('tag')))
    for data, path in runs:
        s = data.get('summary', {})
        rows.append(
            f'| {data["suite"]} | {data.get("tag") or "default"} | {s.get("scored")} | '
            f'{s.get("n_pred_rooms")} / {s.get("n_gt_rooms")} | {s.get("room_errors")} | '
            f'{_f(s.get("room_error_rate_pooled"))} | {_f(s.get("precision_micro"))} | '
            f'{_f(s.get("recall_micro"))} | {_f(s.get("iou_mean_gt"))} | '
            f'{_f(s.get("ari"), 3)} | {_f(s.get("seconds_median"))} | '
            f'{_f(s.get("peak_rss_mib_max"), 0)} | {data.get("commit", "-")} | '
            f'[{path.stem}]({Path(folder).name}/{path.stem}.md) |')
    if not rows:
        print(f'no benchmark results in {folder}', file=sys.stderr)
        return 1
    print('| suite | variant | maps | rooms found / true | room errors | room error rate % | '
          'precision micro | recall micro | IoU mean gt | ARI | median s | max peak MiB | '
          'commit | details |')
    print('|' + '---|' * 14)
    print('\n'.join(rows))
    return 0


if __name__ == '__main__':
    sys.exit(main(*sys.argv[1:2]))
