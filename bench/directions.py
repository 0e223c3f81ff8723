#!/usr/bin/env python3
"""How close dom1 and dom2 (§3.1) come to the walls (a table for docs/).

    .venv/bin/python bench/directions.py [--suite synthetic] [--maps a,b,...] [--data DIR]
        [--param NAME=VALUE]

For each scan of the suite, the dominant directions are estimated as the pipeline does
(``estimate_dominant_directions`` with the parameters' seed) and compared with the walls:

* synthetic: the wall-normal yaws of the building's layout (turned by its yaw) that carry at
  least 2 m of wall; the error is the angle to the nearest of them;
* ipa and rose2: the maps are drawn on a pixel grid, so the error is the angle to the nearest
  multiple of 90 deg. That is the walls' direction on the maps drawn along the grid, not on
  maps of turned or oblique buildings (freiburg_building101, office_e).

One run each (deterministic; the time is that of the estimate alone).
"""

from __future__ import annotations

import argparse
import time

from _cases import add_case_arguments, chosen_cases
import numpy as np

from room_segmentation.core import directions
from room_segmentation.simulation.buildings import office_building


def _axis_angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle between undirected yaws [deg], in [0, 90]."""
    d = np.abs(a - b) % 180.0
    return np.minimum(d, 180.0 - d)


def _wall_yaws(loader, min_length: float = 2.0) -> np.ndarray:
    """Wall-normal yaws [deg] of a synthetic case's layout with at least ``min_length`` of wall."""
    layout = office_building(seed=loader.index, **loader.kwargs)
    total: dict[float, float] = {}
    for room in layout.rooms:
        p = np.asarray(room.polygon)
        edge = np.roll(p, -1, axis=0) - p
        yaws = (np.degrees(np.arctan2(edge[:, 1], edge[:, 0])) + 90.0 + layout.yaw_deg) % 180.0
        for yaw, length in zip(np.round(yaws, 6), np.linalg.norm(edge, axis=1)):
            total[yaw] = total.get(yaw, 0.0) + length
    return np.array([yaw for yaw, length in total.items() if length >= min_length])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_case_arguments(ap, 'synthetic', None)
    args = ap.parse_args(argv)
    params, cases = chosen_cases(ap, args)
    print('| map | dom1 yaw | dom2 yaw | dom1 error | dom2 error | seconds |')
    print('|---|---|---|---|---|---|')
    errors = []
    for case in cases:
        name, loader = case.name, case.load
        scan = loader()
        start = time.perf_counter()
        dom = directions.estimate_dominant_directions(scan.points, params,
                                                      np.random.default_rng(params.random_seed))
        seconds = time.perf_counter() - start
        yaw = np.degrees(np.arctan2(dom[:, 1], dom[:, 0])) % 180.0
        truth = _wall_yaws(loader) if args.suite == 'synthetic' else np.array([0.0, 90.0])
        err = np.array([_axis_angle(y, truth).min() for y in yaw])
        errors.append(err)
        print(f'| {name} | {yaw[0]:.2f} | {yaw[1]:.2f} | {err[0]:.2f} | {err[1]:.2f} '
              f'| {seconds:.1f} |', flush=True)
    e = np.array(errors)
    print()
    print(f'{len(e)} maps: median error dom1 {np.median(e[:, 0]):.2f} deg, dom2 '
          f'{np.median(e[:, 1]):.2f} deg; largest {e[:, 0].max():.2f} / {e[:, 1].max():.2f} deg; '
          f'maps with an error above 1 deg: {int((e.max(axis=1) > 1.0).sum())}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
