"""Run the pipeline over a suite and write Markdown tables, JSON and pictures (issue 3, part 4).

For every case: build its scan (simulation or map extrusion), run
:func:`room_segmentation.core.segment_rooms` with one parameter set, score the labels with
:func:`.metrics.evaluate_points`, and record a per-stage diagnosis:

* ``interior %``: ground-truth floor within one voxel of an interior stack (§3.1);
* ``leak %``: interior cells farther than 0.5 m from every ground-truth room;
* ``labelled %``: ground-truth floor cells with a predicted room (§3.3-3.4);
* ``merged``: ground-truth rooms whose largest segment is also the largest of another room;
* ``split``: ground-truth rooms covered for >= 20 % each by two or more segments;
* ``merge ceiling``: recall and IoU once the segments are joined as the ground truth would join
  them (:func:`.metrics.merge_segments_by_ground_truth`), i.e. with perfect merging after
  §3.3; ``+ fill``: and with the unlabelled ground-truth floor given its room's segment
  (:func:`.metrics.fill_unlabelled_by_ground_truth`). What these still miss lies in segments
  that cross a ground-truth boundary.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
import json
import math
import os
from pathlib import Path
import statistics
import time
from typing import Callable

import numpy as np

from ..core.result import QUERY_TOLERANCE
from .metrics import (
    FloorMetrics,
    adjusted_rand_index,
    ceilings,
    evaluate_points,
    floor_metrics,
    rasterize_labels,
    room_areas,
    sample_cell_map,
)
from .suites import Case

QUALITY_BARS = {
    'rose2': [('precision_micro', '>=', 90.0), ('recall_micro', '>=', 93.0),
              ('iou_mean_gt', '>=', 78.0)],
    'ipa': [('room_error_rate_pooled', '<=', 15.0), ('recall_micro', '>=', 90.0)],
    'synthetic': [('room_error_rate_pooled', '<=', 10.0)],
}
"""Suite -> (overall metric, comparison, bar) from issue 3, part 5."""


@dataclass
class CaseResult:
    """Outcome of one case (metrics in %, times in s, memory in bytes)."""

    name: str
    tags: tuple[str, ...]
    n_points: int
    metrics: FloorMetrics | None
    seconds: float
    simulate_seconds: float
    peak_rss_bytes: int
    diagnosis: dict = field(default_factory=dict)
    stages: list[dict] = field(default_factory=list)
    error: str | None = None

    def to_dict(self) -> dict:
        return {
            'name': self.name, 'tags': list(self.tags), 'n_points': self.n_points,
            'metrics': None if self.metrics is None else self.metrics.to_dict(),
            'seconds': round(self.seconds, 3), 'simulate_seconds': round(self.simulate_seconds, 3),
            'peak_rss_bytes': int(self.peak_rss_bytes), 'diagnosis': self.diagnosis,
            'stages': self.stages, 'error': self.error,
        }


def diagnose(seg, gt: np.ndarray, origin: np.ndarray, cell: float, pred: np.ndarray) -> dict:
    """Per-stage diagnosis of a :class:`~room_segmentation.core.Segmentation`.

    Parameters
    ----------
    seg : Segmentation
    gt : (nx, ny) int
        Ground-truth room per floor cell.
    origin : (2,) [m], cell : float [m]
        Grid of ``gt``.
    pred : (nx, ny) int
        The predicted labels projected onto the same cells (as the metrics use them).

    Returns
    -------
    dict
        interior_pct: ground-truth floor within one voxel of an interior stack (§3.1; the
        voxel band along walls is busy, so it does not count as a miss); leak_pct: interior area
        farther than 0.5 m from every ground-truth room; labelled_pct: ground-truth floor with a
        predicted room (§3.3-3.4); merged: ground-truth rooms whose largest segment is also the
        largest of another room; split: rooms covered >= 20 % each by two or more segments;
        merge_recall, merge_iou: recall micro and IoU mean gt [%] with the segments merged by
        the ground truth; fill_recall, fill_iou: the same with the unlabelled floor filled too;
        map_errors, map_recall, map_iou: room errors, recall micro and IoU mean gt of the 2D
        room map itself (``seg.room_map``, what the node's room-id service and room map
        answer with ``query_tolerance`` 0), read at the ground-truth cells; query_errors,
        query_recall, query_iou: the same for the room-id answers with the default tolerance
        (``seg.room_map_within(QUERY_TOLERANCE)``); area_ratio, area_error_pct: median over the
        rooms the room map finds (:func:`.metrics.room_areas`) of reported area / true area,
        and of its distance from 1 [%] (None when it finds none).
    """
    from scipy import ndimage

    interior2d = seg.interior_mask.any(axis=2)
    near_interior = ndimage.binary_dilation(interior2d, structure=np.ones((3, 3), bool))
    maps = np.stack([interior2d, near_interior, seg.room_map,
                     seg.room_map_within(QUERY_TOLERANCE)], axis=2).astype(np.int32)
    on_gt = sample_cell_map(maps, seg.grid.origin[:2], seg.grid.voxel_size, gt.shape, origin,
                            cell)
    inter, covered, room_map = on_gt[..., 0] > 0, on_gt[..., 1] > 0, on_gt[..., 2]
    on_map = floor_metrics(gt, room_map)
    on_query = floor_metrics(gt, on_gt[..., 3])
    true_m2, found_m2 = room_areas(gt, room_map, cell,
                                   {r.room_id: r.area_m2 for r in seg.rooms})
    ratio = found_m2 / true_m2 if len(true_m2) else np.zeros(0)
    in_gt = gt >= 0
    near_gt = ndimage.binary_dilation(in_gt, iterations=max(1, int(round(0.5 / cell))))
    split = 0
    best_of = {}
    for g in np.unique(gt[in_gt]):
        seg_ids, counts = np.unique(pred[(gt == g) & (pred >= 0)], return_counts=True)
        if len(seg_ids) == 0:
            continue
        best_of[int(g)] = int(seg_ids[np.argmax(counts)])
        if np.sum(counts >= 0.2 * (gt == g).sum()) >= 2:
            split += 1
    values = list(best_of.values())
    merged = sum(1 for v in values if values.count(v) > 1)
    return {
        'interior_pct': round(100.0 * float(covered[in_gt].mean()), 1),
        'leak_pct': round(100.0 * float((inter & ~near_gt).sum()) / max(1, inter.sum()), 1),
        'labelled_pct': round(100.0 * float((pred[in_gt] >= 0).mean()), 1),
        'merged': merged,
        'split': split,
        **ceilings(gt, pred),
        'map_errors': on_map.room_errors,
        'map_recall': round(on_map.recall_micro, 2),
        'map_iou': round(on_map.iou_mean_gt, 2),
        'query_errors': on_query.room_errors,
        'query_recall': round(on_query.recall_micro, 2),
        'query_iou': round(on_query.iou_mean_gt, 2),
        'area_ratio': round(float(np.median(ratio)), 3) if len(ratio) else None,
        'area_error_pct': (round(100.0 * float(np.median(np.abs(ratio - 1.0))), 1)
                           if len(ratio) else None),
    }


def run_case(case: Case, params=None, picture: Path | None = None,
             shift: tuple[float, float, float] | None = None) -> CaseResult:
    """Simulate, segment and score one case; failures are recorded, not raised.

    ``shift`` [m] translates the scan and its ground truth before segmenting (the figures
    should not depend on where the building sits relative to the voxel grid).
    """
    from ..core import SegmentationError, segment_rooms

    t0 = time.perf_counter()
    try:
        scan = case.load()
    except (OSError, ValueError) as exc:
        return CaseResult(case.name, case.tags, 0, None, 0.0, 0.0, 0, error=f'load: {exc}')
    if shift is not None:
        offset = np.asarray(shift, dtype=np.float64)
        scan = dataclasses.replace(scan, points=scan.points + offset,
                                   origin=np.asarray(scan.origin) + offset[:2])
    t_sim = time.perf_counter() - t0
    t1 = time.perf_counter()
    try:
        seg = segment_rooms(scan.points, params=params)
    except SegmentationError as exc:
        seconds = time.perf_counter() - t1
        labels = np.full(len(scan.points), -1, dtype=np.int32)
        metrics = evaluate_points(scan.points, labels, scan.gt_raster, scan.origin, scan.cell,
                                  gt_labels=scan.gt_labels)
        return CaseResult(case.name, case.tags, len(scan.points), metrics, seconds, t_sim, 0,
                          error=f'segment: {exc}')
    seconds = time.perf_counter() - t1
    pred = rasterize_labels(scan.points[:, :2], seg.labels, scan.origin, scan.cell,
                            scan.gt_raster.shape)
    metrics = floor_metrics(scan.gt_raster, pred)
    metrics.ari = adjusted_rand_index(scan.gt_labels, seg.labels)
    diagnosis = diagnose(seg, scan.gt_raster, scan.origin, scan.cell, pred)
    stages = [{'name': s.name, 'seconds': round(s.seconds, 3),
               'peak_rss_bytes': int(s.peak_rss_bytes)} for s in seg.stages]
    peak = max((s.peak_rss_bytes for s in seg.stages), default=0)
    if picture is not None:
        from .pictures import comparison_picture

        comparison_picture(picture, seg, scan, title=f'{case.name}: {len(seg.rooms)} rooms '
                           f'found, {metrics.n_gt_rooms} true, {metrics.room_errors} room '
                           f'errors, IoU {metrics.iou_mean_gt:.1f} %')
    return CaseResult(case.name, case.tags, len(scan.points), metrics, seconds, t_sim, peak,
                      diagnosis, stages)


def _run_one(job: tuple) -> dict:
    case, params, picture, shift = job
    return run_case(case, params, picture, shift).to_dict()


def run_suite(cases: list[Case], params=None, jobs: int = 1, picture_dir: Path | None = None,
              pictures: set[str] | None = None,
              progress: Callable[[str], None] | None = None,
              shift: tuple[float, float, float] | None = None) -> list[dict]:
    """Run ``cases`` (``jobs`` in parallel processes) and return one result dict per case."""
    todo = []
    for case in cases:
        pic = None
        if picture_dir is not None and (pictures is None or case.name in pictures):
            pic = picture_dir / f'{case.name}.png'
        todo.append((case, params, pic, shift))
    results = []
    if jobs <= 1:
        for job in todo:
            results.append(_run_one(job))
            _report(results[-1], progress)
        return results
    import multiprocessing as mp

    with mp.get_context('spawn').Pool(jobs, maxtasksperchild=1) as pool:
        for result in pool.imap(_run_one, todo):
            results.append(result)
            _report(result, progress)
    return results


def _report(result: dict, progress: Callable[[str], None] | None) -> None:
    if progress is None:
        return
    m = result['metrics']
    if m is None:
        progress(f'{result["name"]}: failed ({result["error"]})')
        return
    progress(f'{result["name"]}: {m["n_pred_rooms"]}/{m["n_gt_rooms"]} rooms, '
             f'errors {m["room_errors"]}, P {m["precision_micro"]:.1f} R {m["recall_micro"]:.1f}'
             f' IoU {m["iou_mean_gt"]:.1f}, {result["seconds"]:.1f} s')


# ------------------------------------------------------------------------------------------
# summary and Markdown
# ------------------------------------------------------------------------------------------
_MEAN_KEYS = ('precision_micro', 'precision_macro', 'recall_micro', 'recall_macro',
              'iou_mean_gt', 'room_error_rate', 'ari')
_DIAGNOSIS_MEAN_KEYS = ('merge_recall', 'merge_iou', 'fill_recall', 'fill_iou', 'map_recall',
                        'map_iou', 'query_recall', 'query_iou', 'area_ratio', 'area_error_pct')
"""Diagnosis values whose mean over the maps the summary gives."""


def summarize(results: list[dict]) -> dict:
    """Overall figures: means of the per-map metrics, pooled room error rate, medians of time."""
    scored = [r for r in results if r['metrics'] is not None]
    out: dict = {'maps': len(results), 'scored': len(scored)}
    if not scored:
        return out
    for key in _MEAN_KEYS:
        vals = [r['metrics'][key] for r in scored if r['metrics'][key] is not None]
        out[key] = float(np.mean(vals)) if vals else None   # unrounded: bars compare it
    for key in _DIAGNOSIS_MEAN_KEYS:
        vals = [(r.get('diagnosis') or {}).get(key) for r in scored]
        vals = [v for v in vals if v is not None]
        if vals:
            out[key] = round(float(np.mean(vals)), 2 if key != 'area_ratio' else 3)
    for key in ('map_errors', 'query_errors'):
        if all(key in (r.get('diagnosis') or {}) for r in scored):
            out[key] = sum(r['diagnosis'][key] for r in scored)
    gt_rooms = sum(r['metrics']['n_gt_rooms'] for r in scored)
    errors = sum(r['metrics']['room_errors'] for r in scored)
    out['n_gt_rooms'] = gt_rooms
    out['n_pred_rooms'] = sum(r['metrics']['n_pred_rooms'] for r in scored)
    out['room_errors'] = errors
    out['room_error_rate_pooled'] = round(100.0 * errors / max(1, gt_rooms), 2)
    out['seconds_median'] = round(statistics.median(r['seconds'] for r in scored), 2)
    out['seconds_total'] = round(sum(r['seconds'] for r in scored), 1)
    out['peak_rss_mib_max'] = round(max(r['peak_rss_bytes'] for r in scored) / 2**20, 0)
    return out


def check_bars(suite: str, summary: dict) -> list[tuple[str, str, float, float | None, bool]]:
    """(metric, comparison, bar, measured, passed) for each quality bar of ``suite``."""
    rows = []
    for key, op, bar in QUALITY_BARS.get(suite, []):
        value = summary.get(key)
        ok = value is not None and (value >= bar if op == '>=' else value <= bar)
        rows.append((key, op, bar, value, bool(ok)))
    return rows


def _fmt(v, digits: int = 1) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return '-'
    if isinstance(v, float):
        return f'{v:.{digits}f}'
    return str(v)


def markdown_report(suite: str, results: list[dict], summary: dict, command: str,
                    params: dict, picture_links: dict[str, str] | None = None,
                    commit: str = 'unknown') -> str:
    """The Markdown page of one benchmark run."""
    import platform

    lines = [f'# Benchmark: {suite}', '', f'Reproduce with `{command}` (commit {commit}, '
             f'Python {platform.python_version()}, {os.cpu_count()} CPUs). Precision, recall '
             'and IoU in %, over floor area; definitions in docs/evaluation.md.', '']
    bars = check_bars(suite, summary)
    if bars:
        lines += ['## Quality bars', '', '| metric | bar | measured | |', '|---|---|---|---|']
        for key, op, bar, value, ok in bars:
            lines.append(f'| {key} | {op} {bar:g} | {_fmt(value, 3)} | '
                         f'{"pass" if ok else "FAIL"} |')
        lines.append('')
    lines += ['## Overall', '', '| maps | rooms true | rooms found | room errors | error rate '
              '(pooled) % | error rate (mean) % | precision micro | precision macro | '
              'recall micro | recall macro | IoU mean gt | ARI | median s | max peak MiB |',
              '|' + '---|' * 14]
    s = summary
    lines.append(f'| {s.get("scored", 0)}/{s.get("maps", 0)} | {_fmt(s.get("n_gt_rooms"))} | '
                 f'{_fmt(s.get("n_pred_rooms"))} | {_fmt(s.get("room_errors"))} | '
                 f'{_fmt(s.get("room_error_rate_pooled"))} | {_fmt(s.get("room_error_rate"))} | '
                 f'{_fmt(s.get("precision_micro"))} | {_fmt(s.get("precision_macro"))} | '
                 f'{_fmt(s.get("recall_micro"))} | {_fmt(s.get("recall_macro"))} | '
                 f'{_fmt(s.get("iou_mean_gt"))} | {_fmt(s.get("ari"), 3)} | '
                 f'{_fmt(s.get("seconds_median"))} | {_fmt(s.get("peak_rss_mib_max"), 0)} |')
    lines += ['', '## Per map', '',
              '| map | tags | points | rooms found / true | room errors | precision micro | '
              'recall micro | IoU mean gt | ARI | s | peak MiB |', '|' + '---|' * 11]
    for r in results:
        m = r['metrics']
        name = r['name']
        if picture_links and name in picture_links:
            name = f'[{name}]({picture_links[name]})'
        if m is None:
            lines.append(f'| {name} | {" ".join(r["tags"])} | - | failed: {r["error"]} |'
                         ' | | | | | | |')
            continue
        lines.append(
            f'| {name} | {" ".join(r["tags"])} | {r["n_points"]} | {m["n_pred_rooms"]} / '
            f'{m["n_gt_rooms"]} | {m["room_errors"]} | {_fmt(m["precision_micro"])} | '
            f'{_fmt(m["recall_micro"])} | {_fmt(m["iou_mean_gt"])} | {_fmt(m["ari"], 3)} | '
            f'{_fmt(r["seconds"])} | {_fmt(r["peak_rss_bytes"] / 2**20, 0)} |')
    lines += ['', '## Per stage (what goes wrong where)', '',
              'interior % = ground-truth floor within one voxel of interior free space (§3.1); '
              'leak % = interior area farther than 0.5 m from every ground-truth room; '
              'labelled % = ground-truth floor with a predicted room (§3.3-3.4); merged / split '
              '= ground-truth rooms merged with another / split into several segments (§3.3); '
              'R / IoU merged = recall micro / IoU mean gt with the segments joined as the '
              'ground truth would join them (perfect merging after §3.3); + filled = also with '
              'the unlabelled ground-truth floor given the segment of its room. What these miss '
              'lies in segments that cross a ground-truth boundary. Room map = the 2D room map '
              'itself, not the point labels: room errors, R / IoU; room-id answers = the same for '
              f'what rooms/get_room_id answers (query_tolerance {QUERY_TOLERANCE:g} m); area '
              'found / true = median over its rooms found of reported area (Room.area_m2) / '
              'true area, with the median distance from 1 in %.',
              '', '| map | interior % | leak % | labelled % | merged | split | R / IoU merged | '
              'R / IoU merged + filled | room map errors, R / IoU | room-id answers errors, R / '
              'IoU | area found / true, error % | note |', '|' + '---|' * 12]
    for r in results:
        d = r['diagnosis']
        if not d:
            lines.append(f'| {r["name"]} | - | - | - | - | - | - | - | - | - | - | '
                         f'{r["error"] or ""} |')
            continue
        lines.append(f'| {r["name"]} | {d["interior_pct"]} | {d["leak_pct"]} | '
                     f'{d["labelled_pct"]} | {d["merged"]} | {d["split"]} | '
                     f'{_pair(d, "merge")} | {_pair(d, "fill")} | {_room_map(d, "map")} | '
                     f'{_room_map(d, "query")} | {_area(d)} | {_diagnosis_note(d)} |')
    if any(k in summary for k in _DIAGNOSIS_MEAN_KEYS):
        lines.append(f'| **mean** | | | | | | {_pair(summary, "merge")} | '
                     f'{_pair(summary, "fill")} | {_room_map(summary, "map")} | '
                     f'{_room_map(summary, "query")} | {_area(summary)} | |')
    lines += ['', '## Parameters', '', '```json', json.dumps(params, indent=1, sort_keys=True),
              '```', '']
    return '\n'.join(lines)


def _pair(d: dict, kind: str) -> str:
    """'recall / IoU' of a ceiling ('merge' or 'fill'), '-' when not recorded."""
    return f'{_fmt(d.get(kind + "_recall"))} / {_fmt(d.get(kind + "_iou"))}'


def _room_map(d: dict, kind: str) -> str:
    """'errors, recall / IoU' of the room map ('map') or the answers ('query'), '-' if absent."""
    return f'{_fmt(d.get(kind + "_errors"))}, {_pair(d, kind)}'


def _area(d: dict) -> str:
    """'ratio, error %' of the reported room areas, '-' when not recorded."""
    return f'{_fmt(d.get("area_ratio"), 3)}, {_fmt(d.get("area_error_pct"))}'


def _diagnosis_note(d: dict) -> str:
    notes = []
    if d['interior_pct'] < 90:
        notes.append('interior misses floor (3.1)')
    if d['leak_pct'] > 10:
        notes.append('interior leaks outside (3.1)')
    if d['labelled_pct'] < d['interior_pct'] - 10:
        notes.append('interior left unlabelled (3.3)')
    if d['merged']:
        notes.append('rooms merged (3.3)')
    if d['split']:
        notes.append('rooms split (3.3)')
    return '; '.join(notes)
