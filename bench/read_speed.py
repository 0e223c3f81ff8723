#!/usr/bin/env python3
"""Time and peak memory of ``read_points`` per input format, on one cloud written in each.

    .venv/bin/python bench/read_speed.py [--points 10000000] [--repeats 3] [--formats ...]

The cloud is N uniform points in a 60 x 40 x 3 m box (the reading cost does not depend on
the geometry). Each format is written once with an independent writer (PLY: ours, binary
double; PCD: open3d, binary; NPY: numpy; LAS/LAZ: laspy, 0.1 mm scale; E57: pye57, two scans
with a pose each, as two stations), then read ``--repeats`` times, each in a fresh process
(spawn), whose peak resident set size is reported. Prints a Markdown table: file size, median
seconds, peak MiB (the process, numpy and the points included), and how far the read raised
the peak over the process's before it (the reader's own imports included), over the points'
own size (N x 3 float64).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
from pathlib import Path
import resource
import statistics
import tempfile
import time

import numpy as np

FORMATS = ('ply', 'pcd', 'npy', 'las', 'laz', 'e57')


def write_cloud(folder: Path, fmt: str, points: np.ndarray) -> Path:
    """``points`` written as ``fmt`` into ``folder`` by that format's own writer."""
    path = folder / f'cloud.{fmt}'
    if fmt == 'ply':
        from room_segmentation.io import write_ply

        write_ply(path, points, double=True)
    elif fmt == 'pcd':
        import open3d as o3d

        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
        o3d.io.write_point_cloud(str(path), cloud, write_ascii=False)
    elif fmt == 'npy':
        np.save(path, points)
    elif fmt in ('las', 'laz'):
        import laspy

        header = laspy.LasHeader(point_format=3, version='1.2')
        header.scales = [1e-4] * 3
        header.offsets = points.min(axis=0)
        las = laspy.LasData(header)
        las.x, las.y, las.z = points.T
        las.write(path)
    elif fmt == 'e57':
        import pye57

        half = len(points) // 2
        with pye57.E57(str(path), mode='w') as e57:
            for part, t in ((points[:half], [10.0, 0.0, 0.0]), (points[half:], [0.0, 5.0, 0.0])):
                local = part - np.asarray(t)
                e57.write_scan_raw({'cartesianX': local[:, 0], 'cartesianY': local[:, 1],
                                    'cartesianZ': local[:, 2]},
                                   rotation=np.array([1.0, 0.0, 0.0, 0.0]),
                                   translation=np.asarray(t))
    else:
        raise ValueError(f'unknown format {fmt}')
    return path


def _peak_rss() -> int:
    """This process's peak resident set size [bytes] (VmHWM: ru_maxrss survives exec)."""
    for line in Path('/proc/self/status').read_text().splitlines():
        if line.startswith('VmHWM:'):
            return int(line.split()[1]) * 1024
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def _read_once(path: str) -> tuple[float, int, int, int]:
    """In a fresh process: (seconds, peak RSS before and after [bytes], points read)."""
    from room_segmentation.io import read_points

    before = _peak_rss()
    started = time.perf_counter()
    points = read_points(path)
    seconds = time.perf_counter() - started
    return seconds, before, _peak_rss(), len(points)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--points', type=int, default=10_000_000)
    ap.add_argument('--repeats', type=int, default=3)
    ap.add_argument('--formats', default=','.join(FORMATS),
                    help=f'comma separated, of {", ".join(FORMATS)}')
    args = ap.parse_args(argv)
    formats = [f for f in args.formats.split(',') if f]
    for fmt in formats:
        if fmt not in FORMATS:
            ap.error(f'unknown format {fmt!r}; choose from {", ".join(FORMATS)}')
    rng = np.random.default_rng(0)
    points = rng.uniform(0.0, 1.0, (args.points, 3)) * [60.0, 40.0, 3.0]
    own = points.nbytes
    context = mp.get_context('spawn')
    print(f'| format | points | file MB | read s (median of {args.repeats}) | peak MiB '
          '| peak over the process before, / points |')
    print('|---|---|---|---|---|---|')
    with tempfile.TemporaryDirectory() as folder:
        for fmt in formats:
            path = write_cloud(Path(folder), fmt, points)
            runs = []
            for _ in range(args.repeats):
                with context.Pool(1) as pool:
                    runs.append(pool.apply(_read_once, (str(path),)))
            assert all(r[3] == len(points) for r in runs), fmt
            seconds = statistics.median(r[0] for r in runs)
            peak = max(r[2] for r in runs)
            extra = max(r[2] - r[1] for r in runs)
            print(f'| {fmt.upper()} | {len(points):,} | {path.stat().st_size / 1e6:.0f} '
                  f'| {seconds:.2f} | {peak / 2**20:.0f} | {extra / own:.2f} |', flush=True)
            path.unlink()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
