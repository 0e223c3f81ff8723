"""Benchmark pictures: PF map, predicted rooms and ground-truth rooms side by side."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _rgb(labels: np.ndarray) -> np.ndarray:
    from ..render.palette import room_colours

    rgb = np.ones(labels.shape + (3,))
    inside = labels >= 0
    rgb[inside] = room_colours(labels[inside]) / 255.0
    return rgb


def comparison_picture(path: Path, seg, scan, title: str = '') -> None:
    """Write a PNG with three panels in metres: 2D PF map, predicted rooms, ground truth.

    Parameters
    ----------
    path : Path
        Output PNG, written atomically.
    seg : Segmentation
        Its ``pf_map`` and ``room_map`` on the voxel grid's x/y cells.
    scan : suites.Scan
        Its ``gt_raster`` with ``origin`` and ``cell``.
    title : str
    """
    import matplotlib

    matplotlib.use('Agg')
    from matplotlib.figure import Figure

    from ..io.atomic import atomic_path

    s = seg.grid.voxel_size
    o = seg.grid.origin
    nx, ny = seg.room_map.shape
    seg_extent = (o[0], o[0] + nx * s, o[1], o[1] + ny * s)
    gx, gy = scan.gt_raster.shape
    gt_extent = (scan.origin[0], scan.origin[0] + gx * scan.cell,
                 scan.origin[1], scan.origin[1] + gy * scan.cell)
    xlim = (min(seg_extent[0], gt_extent[0]), max(seg_extent[1], gt_extent[1]))
    ylim = (min(seg_extent[2], gt_extent[2]), max(seg_extent[3], gt_extent[3]))
    aspect = (xlim[1] - xlim[0]) / max(1e-6, ylim[1] - ylim[0])
    width = 15.0
    fig = Figure(figsize=(width, max(2.5, width / 3.0 / aspect + 0.8)), dpi=100)
    axes = fig.subplots(1, 3)
    pf = np.ma.masked_invalid(seg.pf_map.T)
    im = axes[0].imshow(pf, origin='lower', extent=seg_extent, cmap='jet',
                        interpolation='nearest')
    fig.colorbar(im, ax=axes[0], fraction=0.046, pad=0.02, label='PF [m]')
    axes[0].set_title('2D PF map')
    axes[1].imshow(np.transpose(_rgb(seg.room_map), (1, 0, 2)), origin='lower',
                   extent=seg_extent, interpolation='nearest')
    axes[1].set_title(f'predicted rooms ({len(seg.rooms)})')
    n_gt = len(np.unique(scan.gt_raster[scan.gt_raster >= 0]))
    axes[2].imshow(np.transpose(_rgb(scan.gt_raster), (1, 0, 2)), origin='lower',
                   extent=gt_extent, interpolation='nearest')
    axes[2].set_title(f'ground truth ({n_gt})')
    for ax in axes:
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_xlabel('x [m]')
        ax.set_aspect('equal')
    axes[0].set_ylabel('y [m]')
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format='png')
