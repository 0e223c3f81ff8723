#!/usr/bin/env python3
"""The room graph against the doors of the synthetic suite's buildings.

    .venv/bin/python bench/connections.py [--jobs 2] [--min-width 0.45] [--scan-seed 0]

Segments each synthetic building (default parameters) and compares ``Segmentation.connections``
at least ``--min-width`` wide with the doors of its layout. Each segment stands for the
ground-truth room that holds most of its points, so each connection joins two ground-truth
rooms (or one, where a room was split: *inside*). The true room graph joins two rooms when a
door does. Per building: the true edges, those found (some connection joins the two rooms),
the *extra* edges (rooms joined by connections but by no door: a leak through a wall, an open
boundary that is no door, a segment that reaches past a door into the next room), and the
doors *located*: a connection of its two rooms centred within 0.6 m of the door's centre.
``--every-cell`` counts every room cell as passable, without the free-height test of
``core.connections``. Prints a Markdown table per building and the totals.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp

import numpy as np

DOOR_REACH = 0.6
"""Largest distance [m] between a door's centre and the centre of the connection found at it."""


def _measure(job: tuple) -> dict:
    index, kwargs, n_points, scan_seed, min_width, every_cell = job
    from room_segmentation.core import segment_rooms
    from room_segmentation.core.connections import room_connections
    from room_segmentation.evaluation.suites import MISSING_SCANNERS, scan_seed_of
    from room_segmentation.simulation import office_building, simulate

    layout = office_building(seed=index, **kwargs)
    scan = simulate(layout, seed=scan_seed_of(index, scan_seed), n_points=n_points,
                    missing_scanners=MISSING_SCANNERS.get(index, 0.0))
    seg = segment_rooms(scan.points)
    room_of = {}
    for room in seg.rooms:
        gt = scan.gt_labels[(seg.labels == room.room_id) & (scan.gt_labels >= 0)]
        room_of[room.room_id] = int(np.bincount(gt).argmax()) if len(gt) else -1
    doors = []
    for door in (o for o in layout.openings if o.kind == 'door'):
        normal = np.array([-door.direction[1], door.direction[0]])
        sides = layout.room_of_xy(np.stack([door.centre + 0.3 * normal,
                                            door.centre - 0.3 * normal]))
        doors.append((layout.to_world(door.centre[None])[0], set(sides.tolist())))
    connections = (room_connections(seg.room_map, seg.grid.origin[:2], seg.grid.voxel_size)
                   if every_cell else seg.connections)
    wide = [c for c in connections if c.width_m >= min_width]
    joined = [frozenset(room_of[r] for r in c.rooms) for c in wide]
    true_edges = {frozenset(sides) for _, sides in doors if len(sides) == 2}
    found_edges = {e for e in joined if len(e) == 2}
    located = sum(any(e == frozenset(sides) and np.hypot(*(c.centre_xy - centre)) <= DOOR_REACH
                      for c, e in zip(wide, joined)) for centre, sides in doors)
    return {'name': f'synthetic_{index:02d}', 'rooms': len(layout.rooms),
            'segments': seg.n_rooms, 'doors': len(doors), 'edges': len(true_edges),
            'found': len(true_edges & found_edges), 'extra': len(found_edges - true_edges),
            'inside': sum(len(e) == 1 for e in joined), 'located': located}


def main(argv: list[str] | None = None) -> int:
    from room_segmentation.evaluation.suites import SYNTHETIC_BUILDINGS

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--jobs', type=int, default=2)
    ap.add_argument('--min-width', type=float, default=0.45)
    ap.add_argument('--scan-seed', type=int, default=0)
    ap.add_argument('--points', type=int, default=300_000)
    ap.add_argument('--every-cell', action='store_true',
                    help='count every room cell as passable (no free-height test)')
    args = ap.parse_args(argv)
    jobs = [(index, kwargs, args.points, args.scan_seed, args.min_width, args.every_cell)
            for index, kwargs in enumerate(SYNTHETIC_BUILDINGS)]
    with mp.get_context('spawn').Pool(args.jobs, maxtasksperchild=1) as pool:
        rows = pool.map(_measure, jobs)
    keys = ('rooms', 'segments', 'doors', 'edges', 'found', 'extra', 'inside', 'located')
    print('| building | rooms | segments | doors | true edges | found | extra | inside '
          '| doors located |')
    print('|' + '---|' * 9)
    for r in rows:
        print(f"| {r['name']} | " + ' | '.join(str(r[k]) for k in keys) + ' |')
    total = {k: sum(r[k] for r in rows) for k in keys}
    print(f'| **all {len(rows)}** | ' + ' | '.join(str(total[k]) for k in keys) + ' |')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
