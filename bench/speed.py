"""Speed and memory of segment_rooms on simulated buildings of growing size.

Usage: python bench/speed.py [--repeats 3] [--sizes 4,12,24] [--points-per-room 60000]
           [--param NAME=VALUE] [--band]

Each size is an office building with that many rooms along a corridor (half north, half south),
ray-cast with the project's simulator. Prints a Markdown table: floor area, points, voxels,
median wall time per stage over the repeats, and the peak resident memory. ``--param`` changes
a parameter (e.g. ``noise_lone_share=0``: without the noise check of the voxelization);
``--band`` keeps only the points 0.1-2.0 m above the floor (walls alone, as for a 2D costmap,
cut as in bench/robustness.py; docs/method.md, "Walls alone").
"""

import argparse
import statistics
import time

from robustness import _WALLS_ONLY

from room_segmentation.core import segment_rooms
from room_segmentation.evaluation.commands import _params
from room_segmentation.simulation import office_building, simulate


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--repeats', type=int, default=3)
    ap.add_argument('--sizes', default='4,12,24', help='rooms per building, comma separated')
    ap.add_argument('--points-per-room', type=int, default=60_000)
    ap.add_argument('--config', default=None, help='parameters YAML (default: the defaults)')
    ap.add_argument('--param', action='append', default=[], metavar='NAME=VALUE')
    ap.add_argument('--band', action='store_true',
                    help='keep the points 0.1-2.0 m above the floor only (walls alone)')
    args = ap.parse_args()
    params = _params(args)
    rows = []
    stage_names = None
    for n_rooms in (int(v) for v in args.sizes.split(',')):
        layout = office_building(seed=n_rooms, n_north=(n_rooms + 1) // 2, n_south=n_rooms // 2)
        scan = simulate(layout, seed=n_rooms, n_points=args.points_per_room * n_rooms)
        points = _WALLS_ONLY(scan.points, None)[0] if args.band else scan.points
        runs = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            seg = segment_rooms(points, params)
            runs.append((time.perf_counter() - t0, seg))
        stage_names = [s.name for s in runs[0][1].stages]
        med = {name: statistics.median(next(s.seconds for s in seg.stages if s.name == name)
                                       for _, seg in runs) for name in stage_names}
        total = statistics.median(t for t, _ in runs)
        peak = max(s.peak_rss_bytes for _, seg in runs for s in seg.stages)
        seg = runs[0][1]
        area = sum(r.area_m2 for r in seg.rooms)
        voxels = seg.grid.shape[0] * seg.grid.shape[1] * seg.grid.shape[2]
        rows.append((n_rooms, area, len(points), voxels, med, total, peak, seg.n_rooms))
    head = ['side rooms + corridor / found', 'floor m2', 'points', 'voxels'] + stage_names + \
        ['total s', 'peak MiB']
    print('| ' + ' | '.join(head) + ' |')
    print('|' + '---|' * len(head))
    for n, area, npts, vox, med, total, peak, found in rows:
        cells = [f'{n}+1 / {found}', f'{area:.0f}', f'{npts:,}', f'{vox:,}']
        cells += [f'{med[name]:.2f}' for name in stage_names]
        cells += [f'{total:.2f}', f'{peak / 2**20:.0f}']
        print('| ' + ' | '.join(cells) + ' |')


if __name__ == '__main__':
    main()
