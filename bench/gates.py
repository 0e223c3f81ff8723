#!/usr/bin/env python3
"""How far the input checks of the pipeline are from opening, on a suite's scans.

    .venv/bin/python bench/gates.py [--suite synthetic] [--maps a,b,...] [--data DIR]
        [--perturb TEXT ...] [--setups robot05,robot08,...] [--points N] [--summary]

Three checks of ``segment_rooms`` act only on clouds unlike the benchmark's scans, each behind a
share measured on the cloud:

* the missing floor (docs/method.md, "Missing floor"): the share of the non-empty stacks
  *lifted* 1 m or more above the foot of the nearest wall (``interior._missing_floor``, after
  the occupancy, the vertical morphology and the open wall tops, as in the pipeline); a floor
  is laid when it reaches ``missing_floor_min_share`` (0.5);
* walls alone (docs/method.md, "Walls alone"): the share of the stacks the walls enclose that
  are empty (``interior._floor_inside_walls``, the same busy voxels, dom1 of the cloud); a
  floor is laid inside the walls when it reaches ``walls_only_min_share`` (0.5) and the z
  share of the normals (below) is under 0.12 (the summary's last column counts the clouds on
  which ``pipeline.lay_floors`` laid it);
* the up axis (docs/method.md, "Up axis"): of the normals in a busy voxel left after the
  uniform noise (as the pipeline reads them), the shares within 20 deg of z and of x or y
  (``directions.up_axis_shares``), and the shares in the largest plane facing z and x or y
  (``directions.largest_planes``), as ``up_axis_warning`` reads them; a warning
  is given when the z share is under 0.6 of the larger other one, or the largest plane facing
  z under 0.8 of the largest facing x or y, or the z share under 0.12.

Each case of the suite is measured as scanned, after each perturbation of
``bench/robustness.py`` whose name holds a ``--perturb`` text (``all``: every one), and scanned
by each setup of ``bench/scanners.py`` named (upright and on its side). Prints a Markdown
table, one row per cloud; ``--summary`` prints only the ranges per condition. Default
parameters (``--param`` as in the other scripts).
"""

from __future__ import annotations

import argparse
from functools import partial
from typing import NamedTuple

from _cases import add_case_arguments, chosen_cases
import numpy as np
from robustness import PERTURBATIONS
from scanners import SETUPS, _map_scan, _synthetic_scan

from room_segmentation.core import VoxelGrid, directions, interior, voxel_grid
from room_segmentation.core.pipeline import (
    busy_voxels,
    floor_step_voxels,
    lay_floors,
    whole_cloud_occupancy,
)


class WholeCloudBusy(NamedTuple):
    """A whole cloud's kept points, grid, occupancy and busy voxels (``whole_cloud_busy``)."""

    points: np.ndarray
    grid: VoxelGrid
    occupied: np.ndarray
    busy: np.ndarray


def whole_cloud_busy(points: np.ndarray, params) -> WholeCloudBusy:
    """The points kept, grid, occupancy and busy voxels of one cloud as the pipeline makes them.

    ``pipeline.whole_cloud_occupancy`` (the finite points of the main body, their occupancy
    without uniform noise), then the vertical morphology and the open wall tops
    (``pipeline.busy_voxels``); the whole cloud: no storey is cut out.
    """
    cloud = whole_cloud_occupancy(points, params)
    return WholeCloudBusy(*cloud, busy_voxels(cloud.occupied, params))


def cloud_makers(case, suite: str, names: list[str], setups: list[str]) -> list[tuple]:
    """(label, make) per cloud of a case: as scanned, each named perturbation, each setup.

    ``make()`` returns the (N, 3) float64 cloud [m]; the perturbations are those of
    ``bench/robustness.py`` (seed 0), the setups those of ``bench/scanners.py``, each upright
    and on its side.
    """
    points = case.load().points.astype(np.float64)
    clouds = [('as scanned', lambda p=points: p)]
    clouds += [(n, lambda n=n, p=points: PERTURBATIONS[n](p, np.random.default_rng(0))[0])
               for n in names]
    scan = _synthetic_scan if suite == 'synthetic' else _map_scan
    for key in setups:
        def scanned(key=key, scan=scan, load=case.load):
            return scan(load, SETUPS[key][1])[0].astype(np.float64)
        clouds += [(SETUPS[key][0], scanned),
                   (f'{SETUPS[key][0]}, on its side', lambda f=scanned: f()[:, [0, 2, 1]])]
    return clouds


def chosen_clouds(ap: argparse.ArgumentParser, args: argparse.Namespace) -> tuple[list, list]:
    """(perturbation names, setup keys) of ``--perturb`` and ``--setups``."""
    names = [n for n in PERTURBATIONS
             if any(t == 'all' or t in n for t in args.perturb) and n != 'as scanned']
    setups = [k for k in args.setups.split(',') if k]
    for key in setups:
        if key not in SETUPS:
            ap.error(f'unknown setup {key!r}; choose from {", ".join(SETUPS)}')
    return names, setups


def add_cloud_arguments(ap: argparse.ArgumentParser) -> None:
    """``--perturb`` (repeatable) and ``--setups``."""
    ap.add_argument('--perturb', action='append', default=[], metavar='TEXT',
                    help='the perturbations of bench/robustness.py whose name holds TEXT '
                    '(all: every one); repeatable')
    ap.add_argument('--setups', default='', help='comma-separated bench/scanners.py setups')


def gate_shares(points: np.ndarray, params) -> tuple[float, ...]:
    """The lifted share, the up-axis shares and the empty share inside the walls of one cloud.

    Returns (lifted share, z share, larger of the x and y shares, share in the largest plane
    facing z, larger of those facing x and y, share of the enclosed stacks that are empty,
    stacks given a floor inside the walls by ``pipeline.lay_floors``).
    """
    pts, grid, occupied, busy = whole_cloud_busy(points, params)
    height, reach, max_gap = floor_step_voxels(params)
    found = interior._missing_floor(busy, height, reach)
    lifted = float('nan') if found is None else float(found[2])
    found = directions.cloud_normals(                       # as the pipeline reads them
        pts, params, partial(voxel_grid.occupied_at, grid, occupied))
    dom = directions._directions_of_normals(found.normals, params,
                                            np.random.default_rng(params.random_seed))
    inside = interior._floor_inside_walls(busy, height, reach, dom[0], max_gap)
    empty = float('nan') if inside is None else float(inside[2])
    share = directions.up_axis_shares(found.surface)
    planes = directions.largest_planes(found.surface, found.where)
    laid = lay_floors(busy, dom[0], float(share[2]), params).inside_walls
    return (lifted, float(share[2]), float(share[:2].max()), float(planes[2]),
            float(planes[:2].max()), empty, float(laid))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_case_arguments(ap, 'synthetic', None)
    add_cloud_arguments(ap)
    ap.add_argument('--summary', action='store_true', help='print the ranges per condition only')
    ap.add_argument('--points', type=int, default=None,
                    help='points per synthetic scan (default: 300 000, as in the suite)')
    args = ap.parse_args(argv)
    params, cases = chosen_cases(ap, args, **({} if args.points is None
                                              else {'n_points': args.points}))
    names, setups = chosen_clouds(ap, args)
    rows: list[tuple[str, str, tuple[float, ...]]] = []
    for case in cases:
        for label, make in cloud_makers(case, args.suite, names, setups):
            shares = gate_shares(make(), params)
            rows.append((case.name, label, shares))
            if not args.summary:
                if len(rows) == 1:
                    print('| case | cloud | lifted share | normals along z | along x or y '
                          '| largest plane facing z | facing x or y | empty inside walls |')
                    print('|---|---|---|---|---|---|---|---|')
                print(f'| {case.name} | {label} | {shares[0]:.3f} | {shares[1]:.3f} '
                      f'| {shares[2]:.3f} | {shares[3]:.3f} | {shares[4]:.3f} '
                      f'| {shares[5]:.3f} |', flush=True)
    if args.summary:
        print('| cloud | clouds | lifted share | normals along z | along x or y | z / (x or y) '
              '| largest plane z / (x or y) | warned | empty inside walls | floor laid inside |')
        print('|---|---|---|---|---|---|---|---|---|---|')
        for label in dict.fromkeys(r[1] for r in rows):
            got = np.array([r[2] for r in rows if r[1] == label])
            ratio = got[:, 1] / np.maximum(got[:, 2], 1e-9)
            plane = got[:, 3] / np.maximum(got[:, 4], 1e-9)
            warned = int(((ratio < directions.UP_MIN_RATIO)
                          | (plane < directions.PLANE_MIN_RATIO)
                          | (got[:, 1] < directions.UP_MIN_SHARE)).sum())
            lifted = f'{np.nanmin(got[:, 0]):.3f}-{np.nanmax(got[:, 0]):.3f}'
            inside = got[:, 6] > 0
            print(f'| {label} | {len(got)} | {lifted} '
                  f'| {got[:, 1].min():.2f}-{got[:, 1].max():.2f} '
                  f'| {got[:, 2].min():.2f}-{got[:, 2].max():.2f} '
                  f'| {ratio.min():.2f}-{ratio.max():.2f} '
                  f'| {plane.min():.2f}-{plane.max():.2f} | {warned} of {len(got)} '
                  f'| {np.nanmin(got[:, 5]):.3f}-{np.nanmax(got[:, 5]):.3f} '
                  f'| {int(inside.sum())} of {len(got)} |')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
