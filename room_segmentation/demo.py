"""``python -m room_segmentation.demo --output DIR``: simulate a building, segment it, score it.

What ``make demo`` runs.  It simulates the furnished multi-room demo building of
:func:`room_segmentation.simulation.make_demo_building` (with a ground-truth room per point),
writes it to ``DIR/demo_building.ply`` and segments that file through the same code path as
``room-segmentation segment`` (:func:`room_segmentation.cli.segment_command`), writing
``labels.npy``, ``rooms.ply``, ``pf_map.png``, ``room_map.png``, ``rooms.geojson`` (the room
outlines) and ``report.json``.  It then
prints rooms found vs. true rooms and the adjusted Rand index against the ground truth.
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys
import time
from typing import Sequence

import numpy as np

from . import cli

OUTPUT_FILES = {'output': 'rooms.ply', 'labels': 'labels.npy', 'pf_map': 'pf_map.png',
                'room_map': 'room_map.png', 'outlines': 'rooms.geojson', 'report': 'report.json'}
"""segment option (dest) -> file name in the demo folder."""

INPUT_FILE = 'demo_building.ply'


def _parser() -> argparse.ArgumentParser:
    p = cli._Parser(prog='python -m room_segmentation.demo',
                    description='Simulate a multi-room building, segment it and compare with '
                                'its ground truth.')
    p.add_argument('--output', metavar='DIR', type=Path, default=Path('demo_output'),
                   help='folder for the demo files (created; default demo_output)')
    p.add_argument('--seed', type=int, default=0, help='seed of the simulated building')
    p.add_argument('--points', type=int, default=300_000, help='approximate number of points')
    p.add_argument('-q', '--quiet', action='store_true', help='no progress messages')
    return p


def adjusted_rand_index(labels: np.ndarray, gt_labels: np.ndarray) -> float:
    """Adjusted Rand index of ``labels`` vs ``gt_labels`` (both (N,) int).

    Only points with a ground-truth room (``gt_labels >= 0``) count; a predicted -1 is one
    more cluster.
    """
    from sklearn.metrics import adjusted_rand_score

    keep = np.asarray(gt_labels) >= 0
    return float(adjusted_rand_score(np.asarray(gt_labels)[keep], np.asarray(labels)[keep]))


def simulate_building(folder: Path, seed: int, n_points: int) -> tuple[Path, np.ndarray]:
    """Simulate the demo building and write it to ``folder/demo_building.ply``.

    Returns
    -------
    path : Path
        The PLY written (float x, y, z).
    gt_labels : (N,) int32
        Ground-truth room id per point, -1 = no room.
    """
    from .io import write_ply
    from .simulation import make_demo_building

    points, gt_labels = make_demo_building(seed=seed, n_points=n_points)
    path = folder / INPUT_FILE
    write_ply(path, points, comments=(f'room_segmentation demo building, seed {seed}',))
    return path, np.asarray(gt_labels, dtype=np.int32)


def run_demo(folder: Path, seed: int = 0, n_points: int = 300_000, quiet: bool = False) -> dict:
    """Simulate, segment through the CLI code path and score; returns the summary numbers.

    Returns
    -------
    dict
        ``rooms_found``, ``rooms_true``, ``ari``, ``seconds``, ``folder``.
    """
    start = time.perf_counter()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise cli.CliError(f'cannot create {folder}: {exc.strerror or exc}') from None
    if not quiet:
        print(f'[{cli.PROG}] simulating the demo building (seed {seed})', file=sys.stderr)
    input_path, gt_labels = simulate_building(folder, seed, n_points)
    argv = ['segment', str(input_path)]
    for dest, name in OUTPUT_FILES.items():
        argv += ['--' + dest.replace('_', '-'), str(folder / name)]
    argv += ['--quiet'] if quiet else []
    run = cli.segment_command(cli.build_parser(argv).parse_args(argv))
    return {
        'rooms_found': run.segmentation.n_rooms,
        'rooms_true': int(np.unique(gt_labels[gt_labels >= 0]).size),
        'ari': adjusted_rand_index(run.segmentation.labels, gt_labels),
        'seconds': time.perf_counter() - start,
        'folder': folder,
    }


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m room_segmentation.demo``; returns the exit status."""
    def run() -> int:
        args = _parser().parse_args(argv)
        result = run_demo(args.output, args.seed, args.points, args.quiet)
        print(f'demo: {result["rooms_found"]} rooms found, {result["rooms_true"]} true; '
              f'adjusted Rand index {result["ari"]:.3f}; {result["seconds"]:.1f} s; '
              f'files in {result["folder"]}/')
        return 0

    return cli.guarded(run)


if __name__ == '__main__':
    sys.exit(main())
