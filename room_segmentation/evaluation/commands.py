"""``room-segmentation evaluate`` and ``room-segmentation benchmark`` (registered by cli.py).

evaluate PRED GT
    PRED is a labelled PLY (``room_id`` vertex property, as ``segment --output`` writes) or a
    ``.npy`` of labels together with ``--points CLOUD``.  GT is a ground-truth image
    (``--gt-format ipa|rose2``; cell (0, 0) at ``--origin``, default 0 0, 0.05 m cells), a
    ``.npy`` of one room id per point (same order as PRED; the floor raster is then the majority
    ground-truth label per ``--cell`` cell), or a 2D ``.npy`` raster with ``--origin`` and
    ``--cell``.  Prints every metric of :mod:`.metrics` and the merge and fill ceilings
    (:func:`.metrics.ceilings`); ``--json`` also writes them.

benchmark SUITE
    Runs the pipeline over a suite (synthetic, ipa, rose2) and writes
    ``OUTPUT/<suite>[-<tag>].md`` and ``.json`` and pictures in ``PICTURES/<suite>[-<tag>]/``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import shlex
import sys
from typing import Callable

import numpy as np

from .metrics import FloorMetrics, evaluate_points, rasterize_labels

PROG = 'room-segmentation'


class EvaluationInputError(ValueError):
    """Bad input to ``evaluate``/``benchmark``; the message is one line for the user."""


def _error(message: object) -> int:
    print(f'{PROG}: error: ' + ' '.join(str(message).split()), file=sys.stderr, flush=True)
    return 1


# ------------------------------------------------------------------------------------------
# evaluate
# ------------------------------------------------------------------------------------------
def configure_evaluate_parser(parser: argparse.ArgumentParser) -> None:
    """Add the ``evaluate`` arguments to ``parser``."""
    parser.description = ('Score a segmentation against ground truth over floor area '
                          '(room errors, precision/recall micro and macro, IoU, ARI).')
    parser.add_argument('pred', metavar='PRED', type=Path,
                        help='labelled PLY (room_id property) or labels .npy (with --points)')
    parser.add_argument('gt', metavar='GT', type=Path,
                        help='ground-truth image (.png, see --gt-format) or .npy (per-point '
                             'labels or a 2D raster)')
    parser.add_argument('--points', metavar='CLOUD', type=Path,
                        help='point cloud the labels .npy belongs to (any readable format)')
    parser.add_argument('--gt-format', choices=('ipa', 'rose2'), default='ipa',
                        help='pixel convention of a ground-truth image (default ipa)')
    parser.add_argument('--origin', metavar=('X', 'Y'), type=float, nargs=2,
                        default=(0.0, 0.0), help='corner of raster cell (0, 0) [m]')
    parser.add_argument('--cell', metavar='M', type=float, default=None,
                        help='raster cell size [m] (0.05 for images, 0.1 for per-point GT)')
    parser.add_argument('--min-region-cells', metavar='N', type=int, default=None,
                        help='drop rooms and segments of at most N cells (default 0.25 m2)')
    parser.add_argument('--json', metavar='OUT.json', type=Path, help='write the metrics here')


def _read_prediction(args) -> tuple[np.ndarray, np.ndarray]:
    from ..io import read_points

    suffix = args.pred.suffix.lower()
    if suffix == '.ply':
        return read_labelled_ply(args.pred)
    if suffix == '.npy':
        if args.points is None:
            raise EvaluationInputError('a labels .npy needs --points CLOUD')
        labels = _load_npy(args.pred)
        if labels.ndim != 1 or not np.issubdtype(labels.dtype, np.integer):
            raise EvaluationInputError(f'{args.pred}: expected a 1-D integer array of labels')
        points = read_points(args.points)
        if len(points) != len(labels):
            raise EvaluationInputError(f'{args.points} has {len(points)} points but '
                                       f'{args.pred} has {len(labels)} labels')
        return points, labels
    raise EvaluationInputError(f'{args.pred}: PRED must be a .ply or .npy file')


def _load_npy(path: Path) -> np.ndarray:
    if not path.is_file():
        raise EvaluationInputError(f'{path}: no such file')
    try:
        return np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise EvaluationInputError(f'{path}: not a readable .npy file ({exc})') from None


def read_labelled_ply(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Points (N, 3) float64 [m] and ``room_id`` (N,) int of a labelled PLY file."""
    from ..io.ply import _FORMATS, PLY_TYPES, read_ply_header

    if not path.is_file():
        raise EvaluationInputError(f'{path}: no such file')
    with open(path, 'rb') as stream:
        header = read_ply_header(path, stream)
        vertex = next((e for e in header.elements if e.name == 'vertex'), None)
        if vertex is None or vertex.has_lists:
            raise EvaluationInputError(f'{path}: no plain vertex element')
        names = [n for n, _ in vertex.properties]
        if 'room_id' not in names or not all(a in names for a in 'xyz'):
            raise EvaluationInputError(f'{path}: the vertex element needs x, y, z and room_id')
        if header.elements[0] is not vertex:
            raise EvaluationInputError(f'{path}: the vertex element must come first')
        if header.fmt == 'ascii':
            rows = np.loadtxt(path, skiprows=header.n_lines, max_rows=vertex.count, ndmin=2)
            cols = {n: rows[:, k] for k, n in enumerate(names)}
        else:
            dtype = np.dtype([(n, _FORMATS[header.fmt] + PLY_TYPES[t])
                              for n, t in vertex.properties])
            data = stream.read(vertex.count * dtype.itemsize)
            if len(data) < vertex.count * dtype.itemsize:
                raise EvaluationInputError(f'{path}: truncated vertex data')
            cols = np.frombuffer(data, dtype=dtype, count=vertex.count)
    points = np.column_stack([np.asarray(cols[a], dtype=np.float64) for a in 'xyz'])
    return points, np.asarray(cols['room_id']).astype(np.int64)


def _read_ground_truth(args, points: np.ndarray):
    """(gt_raster, origin, cell, gt_labels or None)."""
    suffix = args.gt.suffix.lower()
    origin = np.asarray(args.origin, dtype=np.float64)
    if suffix in ('.png', '.pgm', '.bmp', '.tif', '.tiff'):
        from ..simulation.maps import RESOLUTION, read_ground_truth

        if not args.gt.is_file():
            raise EvaluationInputError(f'{args.gt}: no such file')
        cell = args.cell or RESOLUTION
        return read_ground_truth(args.gt, args.gt_format), origin, cell, None
    if suffix == '.npy':
        gt = _load_npy(args.gt)
        if not np.issubdtype(gt.dtype, np.integer):
            raise EvaluationInputError(f'{args.gt}: ground truth must be integers')
        if gt.ndim == 1:
            if len(gt) != len(points):
                raise EvaluationInputError(f'{args.gt} has {len(gt)} labels for '
                                           f'{len(points)} points')
            cell = args.cell or 0.1
            ok = np.all(np.isfinite(points), axis=1)
            lo = points[ok, :2].min(axis=0) - cell
            shape = tuple(np.ceil((points[ok, :2].max(axis=0) + cell - lo) / cell).astype(int))
            raster = rasterize_labels(points[ok, :2], gt[ok], lo, cell, shape, vote_cell=None,
                                      fill_radius=0.0)
            return raster, lo, cell, gt
        if gt.ndim == 2:
            if args.cell is None:
                raise EvaluationInputError('a ground-truth raster .npy needs --cell')
            return gt.astype(np.int32), origin, args.cell, None
        raise EvaluationInputError(f'{args.gt}: expected a 1-D or 2-D array')
    raise EvaluationInputError(f'{args.gt}: GT must be an image or a .npy file')


def format_metrics(m: FloorMetrics) -> str:
    """Human-readable lines, one metric per line."""
    rows = [('rooms (ground truth)', m.n_gt_rooms), ('rooms (predicted)', m.n_pred_rooms),
            ('room errors', m.room_errors), ('room error rate %', f'{m.room_error_rate:.1f}'),
            ('precision micro %', f'{m.precision_micro:.2f}'),
            ('precision macro %', f'{m.precision_macro:.2f}'),
            ('recall micro %', f'{m.recall_micro:.2f}'),
            ('recall macro %', f'{m.recall_macro:.2f}'),
            ('IoU mean gt %', f'{m.iou_mean_gt:.2f}'),
            ('adjusted Rand index', '-' if m.ari is None else f'{m.ari:.4f}')]
    if m.ceilings:
        c = m.ceilings
        rows += [('recall / IoU % if merged by the ground truth',
                  f'{c["merge_recall"]:.2f} / {c["merge_iou"]:.2f}'),
                 ('recall / IoU % if merged and the unlabelled floor filled',
                  f'{c["fill_recall"]:.2f} / {c["fill_iou"]:.2f}')]
    return '\n'.join(f'{k}: {v}' for k, v in rows)


def run_evaluate(args: argparse.Namespace) -> int:
    """Run ``evaluate``; returns the exit status (1 with one error line on bad input)."""
    from ..io import PointCloudFormatError

    try:
        points, labels = _read_prediction(args)
        gt, origin, cell, gt_labels = _read_ground_truth(args, points)
        min_cells = args.min_region_cells
        if min_cells is None:
            min_cells = int(round(0.25 / (cell * cell)))
        metrics = evaluate_points(points, labels, gt, origin, cell, gt_labels=gt_labels,
                                  min_region_cells=min_cells, with_ceilings=True)
    except (EvaluationInputError, PointCloudFormatError, ValueError, OSError) as exc:
        return _error(exc)
    print(format_metrics(metrics))
    if args.json is not None:
        try:
            _write_text(args.json, json.dumps(metrics.to_dict(), indent=1))
        except OSError as exc:
            return _error(f'cannot write {args.json}: {exc.strerror or exc}')
    return 0


def _write_text(path: Path, text: str) -> None:
    from ..io.atomic import atomic_path

    path = Path(path)
    with atomic_path(path) as tmp:
        Path(tmp).write_text(text)


# ------------------------------------------------------------------------------------------
# benchmark
# ------------------------------------------------------------------------------------------
def configure_benchmark_parser(parser: argparse.ArgumentParser) -> None:
    """Add the ``benchmark`` arguments to ``parser``."""
    from .suites import SUITES

    parser.description = ('Run the pipeline over a benchmark suite with one parameter set and '
                          'write Markdown tables, JSON and pictures.')
    parser.add_argument('suite', metavar='SUITE', choices=SUITES,
                        help='one of ' + ', '.join(SUITES))
    parser.add_argument('--maps', metavar='NAMES',
                        help='comma-separated case names (or prefixes) to run')
    parser.add_argument('--jobs', metavar='N', type=int, default=1,
                        help='cases run in parallel processes (default 1)')
    parser.add_argument('--data', metavar='DIR', type=Path,
                        help='shared data folder (default $ROOM_SEGMENTATION_DATA or '
                             '../shared/data)')
    parser.add_argument('--config', metavar='PARAMS.yaml', type=Path,
                        help='parameter file (flat or ROS params-file layout)')
    parser.add_argument('--param', metavar='NAME=VALUE', action='append', default=[],
                        help='override one parameter (YAML value), repeatable')
    parser.add_argument('--output', metavar='DIR', type=Path, default=Path('docs/benchmark'),
                        help='folder of the Markdown and JSON results (default docs/benchmark)')
    parser.add_argument('--pictures', metavar='DIR', type=Path, default=Path('docs/img'),
                        help='folder of the pictures (default docs/img)')
    parser.add_argument('--picture-maps', metavar='N|NAMES', default='4',
                        help='draw pictures for the first N cases (default 4; -1 = all, 0 = '
                             'none) or for the comma-separated case names')
    parser.add_argument('--tag', metavar='TAG', default='',
                        help='suffix of the output names, e.g. an ablation variant')
    parser.add_argument('--points', metavar='N', type=int, default=300_000,
                        help='points per synthetic building (default 300000)')
    parser.add_argument('--map-density', metavar='PTS_PER_M2', type=_density,
                        help='points per m2 of free floor in the scans of the ipa and rose2 '
                             'maps (default 1200)')
    parser.add_argument('--scan-seed', metavar='K', type=_scan_seed, default=0,
                        help='scan the same buildings with random draw K (default 0; the '
                             'scan-sampling check of docs/evaluation.md)')
    parser.add_argument('--shift', metavar='DX,DY,DZ', type=_shift,
                        help='translate every scan and its ground truth by this many metres '
                             '(the grid phase check of docs/evaluation.md)')
    parser.add_argument('--check', action='store_true',
                        help='exit with status 3 when a quality bar is missed')
    parser.add_argument('-q', '--quiet', action='store_true', help='no progress on stderr')


def _argument_type(convert: Callable[[str], object], valid: Callable[[object], bool],
                   expected: str) -> Callable[[str], object]:
    """An argparse ``type``: ``convert(text)``, refused with one line unless ``valid``."""
    def parse(text: str):
        try:
            value = convert(text)
        except ValueError:
            value = None
        if value is None or not valid(value):
            raise argparse.ArgumentTypeError(f'expected {expected}, got {text!r}')
        return value
    return parse


_shift = _argument_type(lambda text: tuple(float(v) for v in text.split(',')),
                        lambda v: len(v) == 3 and all(np.isfinite(v)), 'three numbers DX,DY,DZ')
_density = _argument_type(float, lambda v: np.isfinite(v) and v > 0,
                          'a number of points per m2 > 0')
_scan_seed = _argument_type(int, lambda v: v >= 0, 'a whole number >= 0')


def _params(args):
    import yaml

    from ..core import SegmentationParams

    params = SegmentationParams.from_yaml(args.config) if args.config else SegmentationParams()
    changes = {}
    for item in args.param:
        if '=' not in item:
            raise EvaluationInputError(f'--param needs NAME=VALUE, got {item!r}')
        name, value = item.split('=', 1)
        try:
            changes[name.strip()] = yaml.safe_load(value)
        except yaml.YAMLError:
            raise EvaluationInputError(f'--param {name}: bad value {value!r}') from None
    return params.replace(**changes) if changes else params


def _select(cases, maps: str | None):
    if not maps:
        return cases
    wanted = [m.strip() for m in maps.split(',') if m.strip()]
    chosen = [c for c in cases if any(c.name == w or c.name.startswith(w) for w in wanted)]
    if not chosen:
        raise EvaluationInputError(f'no case matches --maps {maps!r}')
    return chosen


def run_benchmark(args: argparse.Namespace) -> int:
    """Run ``benchmark``; returns 0, 1 on bad input, 3 with --check when a bar is missed."""
    from .benchmark import check_bars, markdown_report, run_suite, summarize
    from .suites import SIMULATED_SUITES, build_suite

    try:
        params = _params(args)
        if args.map_density is not None and args.suite in SIMULATED_SUITES:
            raise EvaluationInputError('--map-density sets the scans of the ipa and rose2 maps; '
                                       f'the {args.suite} scans take --points')
        cases = _select(build_suite(args.suite, args.data, n_points=args.points,
                                    scan_seed=args.scan_seed, map_density=args.map_density),
                        args.maps)
        if args.jobs < 1:
            raise EvaluationInputError('--jobs must be >= 1')
        args.output.mkdir(parents=True, exist_ok=True)
    except (EvaluationInputError, ValueError, OSError) as exc:
        return _error(exc)
    commit = _git_commit()                         # the code this process runs
    stem = args.suite + (f'-{args.tag}' if args.tag else '')
    picture_dir = args.pictures / stem
    pictures = _picture_names(cases, args.picture_maps)
    progress = None if args.quiet else (lambda line: print(f'[{PROG}] {line}',
                                                           file=sys.stderr, flush=True))
    results = run_suite(cases, params=params, jobs=args.jobs,
                        picture_dir=picture_dir if pictures else None, pictures=pictures,
                        progress=progress, shift=args.shift)
    summary = summarize(results)
    command = _command_line(args)
    links = {}
    for name in pictures:
        target = picture_dir / f'{name}.png'
        if target.is_file():
            links[name] = _relative(target, args.output)
    text = markdown_report(args.suite, results, summary, command, params.to_dict(), links,
                           commit=commit)
    try:
        _write_text(args.output / f'{stem}.md', text)
        _write_text(args.output / f'{stem}.json', json.dumps(
            {'suite': args.suite, 'tag': args.tag, 'command': command, 'commit': commit,
             'shift': list(args.shift) if args.shift is not None else [0.0, 0.0, 0.0],
             'scan_seed': args.scan_seed, 'map_density': args.map_density,
             'summary': summary,
             'params': params.to_dict(), 'results': results}, indent=1))
    except OSError as exc:
        return _error(f'cannot write the results: {exc}')
    bars = check_bars(args.suite, summary)
    figure = {key: _figure(summary.get(key)) for key in
              ('room_error_rate_pooled', 'precision_micro', 'recall_micro', 'iou_mean_gt')}
    print(f'{args.suite}: {summary.get("scored", 0)} maps, room error rate '
          f'{figure["room_error_rate_pooled"]} %, precision micro '
          f'{figure["precision_micro"]}, recall micro {figure["recall_micro"]}'
          f', IoU mean gt {figure["iou_mean_gt"]}; '
          + ', '.join(f'{k} {"pass" if ok else "FAIL"}' for k, _, _, _, ok in bars)
          + f' -> {args.output / (stem + ".md")}')
    if args.check and not all(ok for *_, ok in bars):
        return 3
    return 0


def _figure(value) -> str:
    """A summary figure for the one-line report: three decimals (bars compare unrounded)."""
    return '-' if value is None else f'{value:.3f}'


def _picture_names(cases, spec: str) -> set[str]:
    try:
        n = int(spec)
    except ValueError:
        return {c.name for c in _select(cases, spec)}
    return {c.name for c in (cases if n < 0 else cases[:n])}


def _git_commit() -> str:
    """Short hash of the checkout the package runs from; '+changes' when its code is edited."""
    import subprocess

    package = Path(__file__).resolve().parents[1]
    try:
        out = subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], capture_output=True,
                             text=True, timeout=10, cwd=package)
        edited = subprocess.run(['git', 'status', '--porcelain', '--', '.'],
                                capture_output=True, text=True, timeout=10, cwd=package)
    except (OSError, subprocess.SubprocessError):
        return 'unknown'
    commit = out.stdout.strip()
    if not commit or out.returncode != 0:
        return 'unknown'
    return commit + ('+changes' if edited.stdout.strip() else '')


def _relative(target: Path, start: Path) -> str:
    import os

    return os.path.relpath(target, start).replace(os.sep, '/')


def _command_line(args) -> str:
    from .suites import SIMULATED_SUITES

    parts = ['room-segmentation', 'benchmark', args.suite]
    if args.maps:
        parts += ['--maps', args.maps]
    if args.config:
        parts += ['--config', str(args.config)]
    for item in args.param:
        parts += ['--param', item]
    if getattr(args, 'shift', None) is not None:
        parts += ['--shift', ','.join(f'{v:g}' for v in args.shift)]
    if getattr(args, 'scan_seed', 0):
        parts += ['--scan-seed', str(args.scan_seed)]
    if getattr(args, 'map_density', None) is not None:
        parts += ['--map-density', f'{args.map_density:g}']
    if args.tag:
        parts += ['--tag', args.tag]
    if args.suite in SIMULATED_SUITES and args.points != 300_000:
        parts += ['--points', str(args.points)]
    return ' '.join(shlex.quote(p) for p in parts)
