"""PNG pictures of the 2D PF map (Fig. 1 bottom of the paper) and of the room map.

Both maps are indexed ``[i, j]`` = (x cell, y cell); cell (i, j) covers
``x in [origin_x + i*s, origin_x + (i+1)*s)`` and likewise in y (s = voxel size).  The
pictures show x to the right and y up, with axes in metres.  Drawing uses matplotlib's
object API on an Agg canvas (no pyplot, no GUI), and files are written atomically.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..io.atomic import atomic_path
from .palette import room_colours

DEFAULT_WIDTH_PX = 1000
"""Width [px] of the pictures unless ``size_px`` is given; the height follows the map."""

_OUTSIDE = np.array([1.0, 1.0, 1.0])
_INTERIOR_UNLABELLED = np.array([0.82, 0.82, 0.82])


@dataclass(frozen=True)
class MapPicture:
    """Where things landed in a rendered picture.

    Pixel boxes are ``left, top, right, bottom`` with row 0 at the top of the image.

    Attributes
    ----------
    path : Path
        The PNG written.
    size_px : (int, int)
        Width and height of the image [px].
    axes_px : (4,) tuple of float
        Box of the map area [px].
    colorbar_px : (4,) tuple of float or None
        Box of the colour bar [px] (PF map only).
    extent_m : (4,) tuple of float
        ``x_min, x_max, y_min, y_max`` [m] shown by the map area.
    label_cells : dict of int -> (int, int)
        Room id -> cell (i, j) where its id is written (room map only).
    """

    path: Path
    size_px: tuple[int, int]
    axes_px: tuple[float, float, float, float]
    colorbar_px: tuple[float, float, float, float] | None
    extent_m: tuple[float, float, float, float]
    label_cells: dict[int, tuple[int, int]] = field(default_factory=dict)

    def pixel_of(self, x: float, y: float) -> tuple[int, int]:
        """Image ``(column, row)`` of the point (x, y) [m]."""
        left, top, right, bottom = self.axes_px
        x0, x1, y0, y1 = self.extent_m
        col = left + (x - x0) / (x1 - x0) * (right - left)
        row = top + (y1 - y) / (y1 - y0) * (bottom - top)
        return int(np.floor(col)), int(np.floor(row))


def _map_and_grid(source: Any, attribute: str, origin: Any, voxel_size: float | None
                  ) -> tuple[np.ndarray, np.ndarray, float]:
    """The 2D map, its xy origin [m] and cell size [m] from a Segmentation or an array."""
    if hasattr(source, attribute) and hasattr(source, 'grid'):
        grid = source.grid
        return (np.asarray(getattr(source, attribute)), np.asarray(grid.origin[:2], float),
                float(grid.voxel_size))
    array = np.asarray(source)
    if array.ndim != 2 or min(array.shape) == 0:
        raise ValueError(f'{attribute} must be a non-empty 2D array, got shape {array.shape}')
    if voxel_size is None or not voxel_size > 0:
        raise ValueError('voxel_size [m] > 0 is required when rendering a bare array')
    xy = np.zeros(2) if origin is None else np.asarray(origin, dtype=float)[:2]
    return array, xy, float(voxel_size)


def _view(mask: np.ndarray, margin: int = 3) -> tuple[slice, slice]:
    """Cells to show: the bounding box of ``mask`` (nx, ny) widened by ``margin`` cells."""
    if not mask.any():
        return slice(0, mask.shape[0]), slice(0, mask.shape[1])
    i = np.flatnonzero(mask.any(axis=1))
    j = np.flatnonzero(mask.any(axis=0))
    return (slice(max(i[0] - margin, 0), min(i[-1] + 1 + margin, mask.shape[0])),
            slice(max(j[0] - margin, 0), min(j[-1] + 1 + margin, mask.shape[1])))


def _extent(view: tuple[slice, slice], origin: np.ndarray, s: float) -> tuple[float, ...]:
    """``x_min, x_max, y_min, y_max`` [m] of the cells in ``view``."""
    return (float(origin[0] + view[0].start * s), float(origin[0] + view[0].stop * s),
            float(origin[1] + view[1].start * s), float(origin[1] + view[1].stop * s))


def auto_size_px(extent: tuple[float, ...], width: int = DEFAULT_WIDTH_PX
                 ) -> tuple[int, int]:
    """Picture size [px] for a map spanning ``extent`` [m]: fixed width, height to fit.

    About 70 % of the width goes to the map; the height adds 170 px for title and axes and
    is clipped to [400, 1400] px, so long buildings give wide, low pictures.
    """
    x0, x1, y0, y1 = extent
    map_height = 0.70 * width * (y1 - y0) / max(x1 - x0, 1e-9)
    return int(width), int(np.clip(round(map_height + 170), 400, 1400))


def _figure(size_px: tuple[int, int], dpi: int):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    width, height = size_px
    if width < 100 or height < 100:
        raise ValueError(f'size_px must be at least 100 x 100, got {size_px}')
    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def _box_px(artist_axes, height: int) -> tuple[float, float, float, float]:
    box = artist_axes.get_window_extent()
    return (float(box.x0), float(height - box.y1), float(box.x1), float(height - box.y0))


def _save(fig, path: Path, dpi: int) -> None:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format='png', dpi=dpi)


def _map_axes(fig, title: str):
    ax = fig.add_subplot(1, 1, 1)
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.set_title(title)
    return ax


def render_pf_map(source: Any, path: str | Path, *, origin: Any = None,
                  voxel_size: float | None = None, title: str | None = None,
                  size_px: tuple[int, int] | None = None, dpi: int = 100) -> MapPicture:
    """Draw the 2D potential-field map like Fig. 1 (bottom) of Bobkov et al. (§3.2).

    Each cell shows the maximum anisotropic PF value of its vertical stack with the jet
    colour map (dark blue = low, red = high); cells without interior free space (NaN) are
    white.  A colour bar gives the PF value in metres.  The view is cropped to the finite
    cells plus a margin of three cells.

    Parameters
    ----------
    source : Segmentation or (nx, ny) float ndarray [m]
        A segmentation (its ``pf_map`` and ``grid`` are used) or a bare PF map.
    path : str or Path
        PNG file to write (atomically).
    origin : (2,) or (3,) array_like [m], optional
        Corner of cell (0, 0) for a bare array (default 0, 0).
    voxel_size : float [m], optional
        Cell size for a bare array (required then).
    title : str, optional
    size_px : (int, int), optional
        Image width and height [px]; default :func:`auto_size_px` of the shown extent.
    dpi : int

    Returns
    -------
    MapPicture
        The file and where the map and the colour bar lie in it.
    """
    from mpl_toolkits.axes_grid1 import make_axes_locatable

    pf_map, xy, s = _map_and_grid(source, 'pf_map', origin, voxel_size)
    pf_map = np.asarray(pf_map, dtype=np.float64)
    finite = np.isfinite(pf_map)
    vmax = float(pf_map[finite].max()) if finite.any() else 1.0
    view = _view(finite)
    extent = _extent(view, xy, s)
    size_px = tuple(size_px) if size_px is not None else auto_size_px(extent)
    fig = _figure(size_px, dpi)
    ax = _map_axes(fig, title or 'PF map: maximum anisotropic PF per vertical stack')
    cmap = _jet()
    shown = np.where(finite, pf_map, np.nan)[view]
    image = ax.imshow(shown.T, origin='lower', extent=extent,
                      cmap=cmap, vmin=0.0, vmax=max(vmax, 1e-6), interpolation='nearest')
    cax = make_axes_locatable(ax).append_axes('right', size='4%', pad=0.15)
    bar = fig.colorbar(image, cax=cax)
    bar.set_label('potential field [m]')
    fig.canvas.draw()
    picture = MapPicture(Path(path), size_px, _box_px(ax, size_px[1]),
                         _box_px(cax, size_px[1]), extent)
    _save(fig, Path(path), dpi)
    return picture


def _jet():
    import matplotlib

    return matplotlib.colormaps['jet'].with_extremes(bad='white')


def room_label_cells(room_map: np.ndarray) -> dict[int, tuple[int, int]]:
    """The cell of each room farthest from the room's boundary (its pole of inaccessibility).

    Writing the room id there keeps it inside the room even for L- or U-shaped rooms.

    Parameters
    ----------
    room_map : (nx, ny) int
        Room id per cell, -1 outside.

    Returns
    -------
    dict of int -> (int, int)
        Room id -> (i, j); cells outside the map count as boundary.
    """
    from scipy import ndimage

    room_map = np.asarray(room_map)
    ids = np.unique(room_map[room_map >= 0])
    shifted = np.where(room_map >= 0, room_map + 1, 0)
    boxes = ndimage.find_objects(shifted)
    cells = {}
    for room_id in ids.tolist():
        box = boxes[room_id]
        mask = np.pad(shifted[box] == room_id + 1, 1)
        i, j = _most_central(ndimage.distance_transform_edt(mask))
        cells[room_id] = (int(i - 1 + box[0].start), int(j - 1 + box[1].start))
    return cells


def _most_central(distance: np.ndarray) -> tuple[int, int]:
    """Of the cells at maximum ``distance``, the one nearest to their mean (ties of a plateau)."""
    best = np.argwhere(distance >= distance.max() - 1e-9)
    k = np.argmin(((best - best.mean(axis=0)) ** 2).sum(axis=1))
    return int(best[k, 0]), int(best[k, 1])


def room_map_rgb(room_map: np.ndarray, interior: np.ndarray | None = None) -> np.ndarray:
    """Colour image of a room map.

    Parameters
    ----------
    room_map : (nx, ny) int
        Room id per cell, -1 outside.
    interior : (nx, ny) bool, optional
        Cells of interior free space; those without a room are light grey (else white).

    Returns
    -------
    rgb : (nx, ny, 3) float in [0, 1]
        Room colours from :func:`.palette.room_colours`; white outside.
    """
    room_map = np.asarray(room_map)
    rgb = np.empty(room_map.shape + (3,))
    rgb[:] = _OUTSIDE
    if interior is not None:
        rgb[np.asarray(interior, bool) & (room_map < 0)] = _INTERIOR_UNLABELLED
    inside = room_map >= 0
    rgb[inside] = room_colours(room_map[inside]) / 255.0
    return rgb


def render_room_map(source: Any, path: str | Path, *, origin: Any = None,
                    voxel_size: float | None = None, title: str | None = None,
                    size_px: tuple[int, int] | None = None, dpi: int = 100) -> MapPicture:
    """Draw the 2D room map: each room in its palette colour with its id at its centre (§3.3).

    The id is written at the room's cell farthest from its boundary
    (:func:`room_label_cells`).  Cells outside every room are white, or light grey where
    the PF map shows interior free space.

    Parameters
    ----------
    source : Segmentation or (nx, ny) int ndarray
        A segmentation (its ``room_map``, ``pf_map`` and ``grid`` are used) or a bare room map.
    path : str or Path
        PNG file to write (atomically).
    origin : (2,) or (3,) array_like [m], optional
        Corner of cell (0, 0) for a bare array (default 0, 0).
    voxel_size : float [m], optional
        Cell size for a bare array (required then).
    title : str, optional
    size_px : (int, int), optional
        Image width and height [px]; default :func:`auto_size_px` of the shown extent.
    dpi : int

    Returns
    -------
    MapPicture
        The file, the map box and the cell where each id is written.
    """
    from matplotlib import patheffects

    room_map, xy, s = _map_and_grid(source, 'room_map', origin, voxel_size)
    interior = None
    if hasattr(source, 'pf_map'):
        interior = np.isfinite(np.asarray(source.pf_map, dtype=np.float64))
    cells = room_label_cells(room_map)
    view = _view((room_map >= 0) | (False if interior is None else interior))
    extent = _extent(view, xy, s)
    size_px = tuple(size_px) if size_px is not None else auto_size_px(extent)
    fig = _figure(size_px, dpi)
    ax = _map_axes(fig, title or f'rooms: {len(cells)}')
    ax.imshow(room_map_rgb(room_map, interior)[view].transpose(1, 0, 2), origin='lower',
              extent=extent, interpolation='nearest')
    outline = [patheffects.withStroke(linewidth=3, foreground='white')]
    for room_id, (i, j) in cells.items():
        ax.text(xy[0] + (i + 0.5) * s, xy[1] + (j + 0.5) * s, str(room_id), ha='center',
                va='center', fontsize=10, fontweight='bold', color='black',
                path_effects=outline)
    fig.canvas.draw()
    picture = MapPicture(Path(path), size_px, _box_px(ax, size_px[1]), None, extent, cells)
    _save(fig, Path(path), dpi)
    return picture
