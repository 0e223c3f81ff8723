"""The ``room-segmentation`` command line: ``segment`` plus lazily loaded subcommands.

``room-segmentation segment INPUT`` reads a point cloud, runs
:func:`room_segmentation.core.segment_rooms` and writes any of: a labelled PLY, a labels
``.npy``, the PF-map and room-map pictures and a JSON report.  Everything is computed first
and the outputs are written last, all or none: a failure leaves no output file behind.

Errors print exactly one line ``room-segmentation: error: ...`` on stderr and exit with 2
(usage: bad option or parameter value, bad parameter file) or 1 (input, processing or output).
Set ``ROOM_SEGMENTATION_DEBUG=1`` to get a traceback for unexpected errors.

The ``bag``/``replay`` (``room_segmentation.ros.bag_tools``) and ``evaluate``/``benchmark``
(``room_segmentation.evaluation.commands``) subcommands are imported only when used, so a
missing dependency of one never breaks ``segment``.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
import importlib
import json
import os
from pathlib import Path
import resource
import sys
import time
import traceback
from typing import Any, Callable, Sequence

import numpy as np

from . import __version__

PROG = 'room-segmentation'

LAZY_COMMANDS: dict[str, tuple[str, str, str, str]] = {
    'bag': ('room_segmentation.ros.bag_tools', 'configure_bag_parser', 'run_bag',
            'segment the point clouds of a ROS 2 bag'),
    'replay': ('room_segmentation.ros.bag_tools', 'configure_replay_parser', 'run_replay',
               'replay a ROS 2 bag through the room segmentation node'),
    'evaluate': ('room_segmentation.evaluation.commands', 'configure_evaluate_parser',
                 'run_evaluate', 'score a segmentation against ground truth'),
    'benchmark': ('room_segmentation.evaluation.commands', 'configure_benchmark_parser',
                  'run_benchmark', 'run the benchmark suites'),
}
"""Subcommand -> (module, configure-parser function, run function, help)."""

OUTPUT_SUFFIXES = {'output': '.ply', 'labels': '.npy', 'pf_map': '.png', 'room_map': '.png',
                   'outlines': '.geojson', 'report': '.json'}
"""Option (dest) -> required file extension of that output."""


class CliError(Exception):
    """A failure reported as one ``room-segmentation: error: ...`` line and an exit code."""

    def __init__(self, message: str, code: int = 1):
        super().__init__(message)
        self.code = code


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose usage errors are one line and exit status 2."""

    def error(self, message: str):
        raise CliError(message, code=2)


def _one_line(message: Any) -> str:
    return ' '.join(str(message).split()) or 'unknown error'


def print_error(message: Any) -> None:
    """Print ``room-segmentation: error: <message>`` as a single line on stderr."""
    print(f'{PROG}: error: {_one_line(message)}', file=sys.stderr, flush=True)


# --- parser -----------------------------------------------------------------------------------

def _chosen_command(argv: Sequence[str]) -> str | None:
    for token in argv:
        if not token.startswith('-'):
            return token
    return None


def _add_segment_parser(subparsers) -> None:
    p = subparsers.add_parser(
        'segment', help='segment a point-cloud file into rooms',
        description='Segment an indoor point cloud into rooms (Bobkov et al., ICME 2017). '
                    'Input formats: PLY, PCD, XYZ/TXT/CSV/PTS, NPY, LAS/LAZ, E57.',
        epilog='All outputs are written at the end, all or none. Exit status: 0 success, '
               '1 input, processing or output error, 2 usage error (options, parameters).')
    p.add_argument('input', metavar='INPUT', type=Path, help='point-cloud file')
    p.add_argument('-o', '--output', metavar='OUT.ply', type=Path,
                   help='binary PLY of the input points with room_id and a colour per room')
    p.add_argument('--labels', metavar='OUT.npy', type=Path,
                   help='int32 room id per input point (-1 = no room)')
    p.add_argument('--pf-map', metavar='PF.png', type=Path, help='picture of the 2D PF map')
    p.add_argument('--room-map', metavar='ROOMS.png', type=Path,
                   help='picture of the 2D room map')
    p.add_argument('--outlines', metavar='ROOMS.geojson', type=Path,
                   help="GeoJSON of every room's outline on the room map (metres, plan x, y)")
    p.add_argument('--outline-tolerance', metavar='M', type=float, default=0.0,
                   help='simplify the outlines within M metres, neighbouring rooms sharing '
                        "their edges (default 0: the room map's cell edges exactly)")
    p.add_argument('--report', metavar='REPORT.json', type=Path,
                   help='rooms, timings, memory and parameters as JSON')
    p.add_argument('--config', metavar='PARAMS.yaml', type=Path,
                   help='parameter file (flat or ROS params-file layout)')
    p.add_argument('--up', choices=('z', 'y'), default='z',
                   help='vertical axis of the input (default z); y-up input is rotated to z-up')
    p.add_argument('--voxel-size', metavar='M', type=float,
                   help='voxel edge length [m] (overrides the parameter file)')
    p.add_argument('--storey', metavar='K', type=int,
                   help='segment storey K (0 = lowest) of a multi-storey cloud alone (overrides '
                        'the parameter file); without it every storey is segmented, each alone, '
                        'and a picture is written per storey (NAME_storeyK.png)')
    p.add_argument('--ids-from', metavar='EARLIER.ply', type=Path,
                   help="an earlier run's labelled PLY (--output) of the same building, in the"
                        ' same frame: each room takes the id of the room it overlaps there, on'
                        " at least half of the smaller one's floor (a rescan keeps its ids)")
    p.add_argument('-q', '--quiet', action='store_true', help='no progress messages on stderr')
    p.set_defaults(handler=_run_segment)


def _unavailable(name: str, reason: str) -> Callable[[argparse.Namespace], int]:
    def run(args: argparse.Namespace) -> int:
        raise CliError(f"the '{name}' subcommand is not available: {reason}")

    return run


def _add_lazy_parser(subparsers, name: str, load: bool) -> None:
    module_name, configure_name, run_name, help_text = LAZY_COMMANDS[name]
    p = subparsers.add_parser(name, help=help_text, description=help_text)
    if not load:
        return
    try:
        module = importlib.import_module(module_name)
        configure, run = getattr(module, configure_name), getattr(module, run_name)
    except Exception as exc:  # ImportError, or a dependency failing at import time
        p.set_defaults(handler=_unavailable(name, f'{type(exc).__name__}: {exc}'),
                       accepts_any_arguments=True)
        return
    configure(p)
    p.set_defaults(handler=run)


def build_parser(argv: Sequence[str] = ()) -> argparse.ArgumentParser:
    """The ``room-segmentation`` parser.

    Parameters
    ----------
    argv : sequence of str
        The arguments about to be parsed: only the lazily loaded subcommand named there (if
        any) has its module imported.
    """
    parser = _Parser(prog=PROG, description='Room segmentation of indoor 3D point clouds with '
                                            'anisotropic potential fields.')
    parser.add_argument('--version', action='version', version=f'{PROG} {__version__}')
    subparsers = parser.add_subparsers(dest='command', metavar='COMMAND')
    _add_segment_parser(subparsers)
    chosen = _chosen_command(argv)
    for name in LAZY_COMMANDS:
        _add_lazy_parser(subparsers, name, load=(name == chosen))
    return parser


# --- segment ----------------------------------------------------------------------------------

@dataclass
class SegmentRun:
    """What ``segment`` computed and wrote.

    Attributes
    ----------
    points : (N, 3) float64 ndarray [m]
        The input points in the input frame.
    segmentation : Segmentation or BuildingSegmentation
        The pipeline result (in the z-up frame): a BuildingSegmentation when the cloud held
        several storeys and every one was segmented.
    report : dict
        The JSON report.
    written : list of Path
        Output files written.
    seconds : float
        Wall time of the whole command [s].
    outline_tolerance : float [m]
        Simplification of the written outlines (``--outline-tolerance``; 0 = exact).
    """

    points: np.ndarray
    segmentation: Any
    report: dict
    written: list[Path] = field(default_factory=list)
    seconds: float = 0.0
    outline_tolerance: float = 0.0


def _load_params(args: argparse.Namespace):
    from .core import SegmentationParams
    from .core.result import OUTLINE_TOLERANCE

    try:
        params = (SegmentationParams.from_yaml(args.config) if args.config is not None
                  else SegmentationParams())
        if args.voxel_size is not None:
            params = params.replace(voxel_size=args.voxel_size)
        if args.storey is not None:
            params = params.replace(storey=args.storey)
    except ValueError as exc:
        raise CliError(exc, code=2) from None
    if not OUTLINE_TOLERANCE.contains(args.outline_tolerance):
        raise CliError(f'--outline-tolerance must be {OUTLINE_TOLERANCE.describe()}, got'
                       f' {args.outline_tolerance:g}', code=2)
    return params


def _planned_outputs(args: argparse.Namespace) -> dict[str, Path]:
    """Requested outputs, checked before any work: extension, uniqueness, writable folder."""
    outputs = {dest: Path(getattr(args, dest)) for dest in OUTPUT_SUFFIXES
               if getattr(args, dest, None) is not None}
    seen = {Path(os.path.abspath(args.input)): 'the input'}
    for dest, path in outputs.items():
        option = '--' + dest.replace('_', '-')
        if path.suffix.lower() != OUTPUT_SUFFIXES[dest]:
            raise CliError(f'{option} {path}: expected a {OUTPUT_SUFFIXES[dest]} file', code=2)
        key = Path(os.path.abspath(path))
        if key in seen:
            raise CliError(f'{option} {path}: same file as {seen[key]}', code=2)
        seen[key] = option
        _check_writable(path)
    return outputs


def _check_writable(path: Path) -> None:
    folder = path.parent
    if not folder.is_dir():
        raise CliError(f'cannot write {path}: folder {folder} does not exist')
    if not os.access(folder, os.W_OK | os.X_OK):
        raise CliError(f'cannot write {path}: folder {folder} is not writable')
    if path.is_dir():
        raise CliError(f'cannot write {path}: it is a directory')


def _peak_rss_bytes() -> int:
    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024


def build_report(input_path: Path, points: np.ndarray, segmentation, up: str,
                 io_seconds: dict[str, float]) -> dict:
    """The JSON report of one ``segment`` run.

    Parameters
    ----------
    input_path : Path
    points : (N, 3) ndarray [m]
        Input points (input frame).
    segmentation : Segmentation
    up : {'z', 'y'}
        Up axis of the input; room centroids and boxes are reported in the input frame.
    io_seconds : dict of str -> float
        Wall time [s] of reading (and other non-pipeline work) by name.

    Returns
    -------
    dict
        JSON-serialisable: version, input, rooms (id, point count, floor area [m2], centroid,
        box, clear height [m], volume [m3], floor height [m] along the up axis), connections
        (the two rooms, width [m] and centre of each doorway or open boundary between two
        rooms), per-stage and total time [s] and peak memory [bytes], parameters. The caller
        adds ``total.wall_seconds`` (reading + segmenting, before the outputs are written).
    """
    from .io.axes import box_from_z_up, from_z_up

    storey_results = segmentation.results if _is_building(segmentation) else None
    rooms = []
    for room in segmentation.rooms:
        entry = room.to_dict()
        if storey_results is not None:
            entry['storey'] = segmentation.storey_of_room(room.room_id)
        centroid = from_z_up(np.asarray(room.centroid, float)[None], up)[0]
        low, high = box_from_z_up(np.asarray(room.bbox_min, float),
                                  np.asarray(room.bbox_max, float), up)
        entry.update(centroid=[round(float(v), 4) for v in centroid],
                     bbox_min=[round(float(v), 4) for v in low],
                     bbox_max=[round(float(v), 4) for v in high])
        rooms.append(entry)
    per_storey = storey_results if storey_results is not None else [(None, segmentation)]
    connections = [
        {'rooms': list(c.rooms), 'width_m': round(float(c.width_m), 4),
         'centre': [round(float(v), 4) for v in from_z_up(seg.connection_centre(c)[None],
                                                          up)[0]],
         **({} if k is None else {'storey': k})}
        for k, seg in per_storey for c in seg.connections]
    stages = [{'name': s.name, 'seconds': round(float(s.seconds), 4),
               'peak_rss_bytes': int(s.peak_rss_bytes), **({} if k is None else {'storey': k})}
              for k, seg in per_storey for s in seg.stages]
    labels = np.asarray(segmentation.labels)
    report = {
        'room_segmentation_version': __version__,
        'input': {'path': str(input_path), 'point_count': int(len(points)),
                  'finite_point_count': int(np.isfinite(points).all(axis=1).sum()),
                  'up_axis': up},
        'coordinate_frame': 'input' if up == 'z' else 'input (y up); maps are z-up',
        'n_rooms': len(rooms),
        'labelled_point_count': int((labels >= 0).sum()),
        'rooms': rooms,
        'connections': connections,
        'stages': stages,
        'total': {'pipeline_seconds': round(sum(s['seconds'] for s in stages), 4),
                  'io_seconds': {k: round(v, 4) for k, v in io_seconds.items()},
                  'peak_rss_bytes': max([s['peak_rss_bytes'] for s in stages]
                                        + [_peak_rss_bytes()])},
        'params': per_storey[0][1].params.replace(storey=-1).to_dict()
        if storey_results is not None else segmentation.params.to_dict(),
        'warnings': list(segmentation.warnings),
    }
    if storey_results is None:
        report['grid'] = _grid_entry(segmentation.grid)
        return report
    levels = segmentation.levels
    report['storeys'] = [
        {'storey': k, 'floor_z': round(float(levels.floors[k]), 4),
         'top_z': (round(float(levels.splits[k]), 4) if k < len(levels.splits) else None),
         **({'n_rooms': len(seg.rooms), 'room_ids': [r.room_id for r in seg.rooms],
             'grid': _grid_entry(seg.grid)} if seg is not None
            else {'n_rooms': 0, 'room_ids': [], 'error': segmentation.errors[k]})}
        for k, seg in enumerate(segmentation.storeys)]
    return report


def _is_building(segmentation) -> bool:
    """Whether ``segmentation`` holds several storeys (a BuildingSegmentation)."""
    from .core import BuildingSegmentation

    return isinstance(segmentation, BuildingSegmentation)


def _grid_entry(grid) -> dict:
    return {'origin': [round(float(v), 6) for v in grid.origin],
            'voxel_size': float(grid.voxel_size), 'shape': [int(v) for v in grid.shape]}


def _json_safe(value: Any) -> Any:
    """``value`` with NaN/inf floats replaced by None (strict JSON has no NaN)."""
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def _writers(run: SegmentRun) -> dict[str, Callable[[Path], None]]:
    from .io import write_labelled_ply, write_labels_npy
    from .io.geojson import write_room_outlines
    from .render import render_pf_map, render_room_map

    seg = run.segmentation
    labels = seg.labels

    def report(path: Path) -> None:
        path.write_text(json.dumps(_json_safe(run.report), indent=2, allow_nan=False) + '\n')

    writers = {
        'output': lambda path: write_labelled_ply(path, run.points, labels),
        'labels': lambda path: write_labels_npy(path, labels),
        'outlines': lambda path: write_room_outlines(path, seg, run.report['input']['up_axis'],
                                                     run.outline_tolerance),
        'report': report,
    }
    pictures = {'pf_map': render_pf_map, 'room_map': render_room_map}
    if not _is_building(seg):
        writers.update({dest: (lambda path, r=render: r(seg, path))
                        for dest, render in pictures.items()})
        return writers
    n = len(seg.storeys)
    for k, one in seg.results:                       # one picture per storey
        for dest, render in pictures.items():
            writers[(dest, k)] = (lambda path, r=render, one=one, k=k: r(
                one, path, title=f'storey {k} of {n}: ' + ('PF map' if r is render_pf_map
                                                             else 'rooms')))
    return writers


def _storey_outputs(outputs: dict, building) -> dict:
    """``outputs`` with each picture replaced by one per storey: NAME_storeyK.png.

    Two pictures cannot share a name (:func:`_planned_outputs`), so neither can their
    per-storey files, nor can a .png be one of the other outputs or the input.
    """
    planned = {}
    for dest, path in outputs.items():
        if dest in ('pf_map', 'room_map'):
            for k, _ in building.results:
                planned[(dest, k)] = path.with_name(f'{path.stem}_storey{k}{path.suffix}')
        else:
            planned[dest] = path
    return planned


def write_outputs(outputs: dict[str, Path], writers: dict[str, Callable[[Path], None]]
                  ) -> list[Path]:
    """Write all outputs or none.

    Each output is first written to a temporary file next to it; only when all succeeded are
    they renamed into place.  On any failure every temporary file (and any output already
    renamed) is removed and :class:`CliError` names the output that failed.

    Returns
    -------
    list of Path
        The outputs written, in order.
    """
    from .io.atomic import remove_quietly, temporary_sibling

    staged: list[tuple[Path, Path]] = []
    done: list[Path] = []
    current = None
    try:
        for dest, path in outputs.items():
            current = path
            staged.append((temporary_sibling(path), path))
            writers[dest](staged[-1][0])
        for tmp, path in staged:
            current = path
            os.replace(tmp, path)
            done.append(path)
    except BaseException as exc:
        for leftover in [tmp for tmp, _ in staged] + done:
            remove_quietly(leftover)
        if isinstance(exc, (OSError, ValueError, MemoryError)):
            detail = exc.strerror if isinstance(exc, OSError) and exc.strerror else exc
            raise CliError(f'cannot write {current}: {_one_line(detail)}') from None
        raise
    return done


def segment_command(args: argparse.Namespace) -> SegmentRun:
    """Run ``segment`` for parsed ``args``: read, segment, then write every requested output.

    This is the function ``room-segmentation segment`` and the demo both call.

    Raises
    ------
    CliError, PointCloudFormatError, SegmentationError
        With one-line messages; no output file exists afterwards.
    """
    from .core import carry_room_ids, segment_storeys
    from .io import read_points
    from .io.axes import to_z_up

    start = time.perf_counter()
    log = _progress(args.quiet)
    params = _load_params(args)
    outputs = _planned_outputs(args)
    earlier = _earlier_ids(args)
    points = read_points(args.input)
    read_seconds = time.perf_counter() - start
    log(f'read {len(points)} points from {args.input}: {read_seconds:.2f} s')
    segmentation = segment_storeys(to_z_up(points, args.up), params, progress=log)
    if earlier is not None:
        segmentation = carry_room_ids(earlier, segmentation)
    if len(segmentation.storeys) == 1:
        segmentation = segmentation.storeys[0]
    else:
        outputs = _storey_outputs(outputs, segmentation)
    for line in segmentation.warnings:             # shown with --quiet too
        print(f'{PROG}: warning: {line}', file=sys.stderr, flush=True)
    report = build_report(Path(args.input), points, segmentation, args.up,
                          {'read': read_seconds})
    write_start = time.perf_counter()
    report['total']['wall_seconds'] = round(write_start - start, 4)
    run = SegmentRun(points, segmentation, report, outline_tolerance=args.outline_tolerance)
    run.written = write_outputs(outputs, _writers(run))
    if run.written:
        log(f'wrote {len(run.written)} file(s): {time.perf_counter() - write_start:.2f} s')
    run.seconds = time.perf_counter() - start
    return run


def _earlier_ids(args: argparse.Namespace):
    """``--ids-from``: the earlier run's labelled points (z up) as a ``LabelledCloud``, or None."""
    path = getattr(args, 'ids_from', None)
    if path is None:
        return None
    from .core.room_ids import LabelledCloud
    from .evaluation.commands import EvaluationInputError, read_labelled_ply
    from .io.axes import to_z_up

    try:
        points, labels = read_labelled_ply(Path(path))
    except EvaluationInputError as exc:
        raise CliError(f'--ids-from: {exc}') from None
    except (OSError, ValueError) as exc:
        raise CliError(f'--ids-from: {path}: not a labelled PLY ({_one_line(exc)})') from None
    return LabelledCloud(to_z_up(points, args.up), labels)


def _progress(quiet: bool) -> Callable[[str], None]:
    if quiet:
        return lambda message: None
    return lambda message: print(f'[{PROG}] {message}', file=sys.stderr, flush=True)


def summary_line(run: SegmentRun) -> str:
    """One line: rooms found, labelled points, wall time, outputs."""
    labels = np.asarray(run.segmentation.labels)
    n = len(labels)
    labelled = int((labels >= 0).sum())
    where = (f' on {len(run.segmentation.storeys)} storeys' if _is_building(run.segmentation)
             else '')
    line = (f'{run.report["input"]["path"]}: {run.segmentation.n_rooms} rooms{where}, '
            f'{labelled}/{n} points labelled ({100.0 * labelled / max(n, 1):.1f} %), '
            f'{run.seconds:.1f} s')
    if run.written:
        line += ' -> ' + ', '.join(str(p) for p in run.written)
    return line


def _run_segment(args: argparse.Namespace) -> int:
    run = segment_command(args)
    print(summary_line(run), flush=True)
    return 0


# --- entry point ------------------------------------------------------------------------------

def guarded(function: Callable[[], int]) -> int:
    """Call ``function`` and turn every failure into one error line and an exit code.

    Returns
    -------
    int
        The function's exit code; 2 for usage errors, 1 for input/processing errors,
        130 when interrupted.
    """
    from .core import SegmentationError
    from .io import PointCloudFormatError

    try:
        return int(function() or 0)
    except CliError as exc:
        print_error(exc)
        return exc.code
    except (PointCloudFormatError, SegmentationError) as exc:
        print_error(exc)
        return 1
    except MemoryError:
        print_error('out of memory (try a larger --voxel-size)')
        return 1
    except KeyboardInterrupt:
        print_error('interrupted')
        return 130
    except BrokenPipeError:
        return 1
    except Exception as exc:  # the last line of defence: never a traceback by default
        if os.environ.get('ROOM_SEGMENTATION_DEBUG'):
            traceback.print_exc()
        print_error(f'internal error: {type(exc).__name__}: {exc} '
                    '(set ROOM_SEGMENTATION_DEBUG=1 for a traceback)')
        return 1


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``room-segmentation`` console script.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name (default ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status.
    """
    argv = list(sys.argv[1:] if argv is None else argv)

    def run() -> int:
        parser = build_parser(argv)
        try:
            args, unknown = parser.parse_known_args(argv)
        except SystemExit as exc:  # --help, --version
            return int(exc.code or 0)
        if unknown and not getattr(args, 'accepts_any_arguments', False):
            parser.error(f'unrecognized arguments: {" ".join(unknown)}')
        if getattr(args, 'handler', None) is None:
            raise CliError('a command is required: segment, ' + ', '.join(LAZY_COMMANDS)
                           + ' (see --help)', code=2)
        return args.handler(args)

    return guarded(run)


if __name__ == '__main__':
    sys.exit(main())
