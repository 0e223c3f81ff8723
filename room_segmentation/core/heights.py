"""Room heights and volumes: the floor and ceiling over each cell of a room (not in the paper).

A facility manager reads a room's clear height and volume next to its floor area. After the
vertical morphology of §3.1 a stack's busy voxels are its floor (the lowest run) and its
ceiling (the highest run): the runs between, table tops and shelves, are freed. The floor and
ceiling heights of a cell are the mean height of the points in the top voxel of the lowest run
and in the bottom voxel of the highest run (the surface points, to a few cm; a point elsewhere
in the stack does not count). The free space over a lower ceiling (a corridor's, beside higher
rooms) lies above the highest run, so it does not count either. Per room:

* ``floor_z`` = the median floor height over its cells (known whenever a floor was seen),
  ``height_m`` = the median over its cells of (ceiling - ``floor_z``): the clear height,
  under a sloped ceiling the median one;
* ``volume_m3`` = the sum over its cells of (ceiling - ``floor_z``) x cell area, the median
  height standing in for cells whose ceiling was not seen (one run only, or a "ceiling" under
  ``MIN_CEILING_M``: a table top in a scan without a ceiling). Furniture does not reduce it:
  the room's volume is that between its floor and its ceiling. A room with a ceiling over
  fewer than ``MIN_CEILING_SHARE`` of its cells has neither height nor volume.

A cloud of more than ``MAX_POINTS`` points is read one point in k for this (a mean per voxel
needs few points).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

MIN_CEILING_M = 1.2
"""A cell's ceiling less than this [m] above the room's floor is taken as not seen."""

MIN_CEILING_SHARE = 0.05
"""A room whose ceiling is seen over fewer than this share of its cells has no height: in a
cloud cut to a band of heights (walls, no ceiling) the tops of shelves and cupboards, over 1-2 %
of a room's cells, would stand in for it. Scans with a ceiling see it over 80-99 % of a
synthetic room's cells and 3-91 % of an extruded ROSE2 room's (fragments seen through a door
the least)."""

MAX_POINTS = 2_000_000
"""At most about this many points (every k-th of a larger cloud) give the surface heights: a
mean per voxel needs few, and 3e7 points would take 3 s instead of 0.3 s."""


class RoomHeights(NamedTuple):
    """Per room id (index): floor height, clear height and volume; NaN where unknown."""

    floor_z: np.ndarray
    """(R,) float64 [m]: median floor height over the room's cells."""
    height_m: np.ndarray
    """(R,) float64 [m]: median clear height over the room's cells."""
    volume_m3: np.ndarray
    """(R,) float64 [m3]: volume between the floor and the ceiling."""


def room_heights(z: np.ndarray, point_voxel: np.ndarray, busy: np.ndarray,
                 room_map: np.ndarray, voxel_size: float, laid: np.ndarray | None = None,
                 z0: float = 0.0) -> RoomHeights:
    """Floor height, clear height and volume of every room of ``room_map``.

    Parameters
    ----------
    z : (M,) float ndarray [m]
        Height of each kept point.
    point_voxel : (M,) int ndarray
        Linear voxel index of each point in the grid of ``busy``.
    busy : (nx, ny, nz) bool ndarray
        Busy voxels after the vertical morphology (§3.1): per stack the floor run and the
        ceiling run.
    room_map : (nx, ny) int ndarray
        Room id per cell, -1 for none.
    voxel_size : float [m]
    laid : (nx, ny, nz) bool ndarray, optional
        Busy voxels that hold no point (a floor laid where the cloud left it out,
        ``pipeline.lay_floors``; also wall tops carried up). A cell whose floor voxel is a
        laid one at the bottom of its stack has its floor at the bottom of that voxel (the
        foot of the nearest wall), and a room with such cells takes its floor from them
        alone, so a cloud without its floor still gets its rooms' floors and clear heights,
        not those of the desk tops (the lowest surfaces with points).
    z0 : float [m]
        Height of the grid's bottom (for ``laid``).

    Returns
    -------
    RoomHeights
        Arrays indexed by room id (``room_map.max() + 1`` entries).
    """
    nz = busy.shape[2]
    n_rooms = int(room_map.max()) + 1 if room_map.size else 0
    floor_k, ceiling_k, lowest_k = _floor_and_ceiling_voxels(busy)
    step = max(1, len(z) // MAX_POINTS)            # every step-th point: a mean per voxel
    z, point_voxel = z[::step], point_voxel[::step]
    cell = point_voxel // nz
    k = point_voxel - cell * nz
    floor_z = _mean_height_in(z, cell, k, floor_k)
    ceiling_z = _mean_height_in(z, cell, k, ceiling_k)
    del cell, k
    on_laid = np.zeros(len(floor_z), dtype=bool)
    if laid is not None:       # a laid floor: a lone busy voxel at the bottom of its stack
        stacks = np.flatnonzero(floor_k >= 0)
        lone = (lowest_k[stacks] == floor_k[stacks]) & laid.reshape(-1, nz)[stacks,
                                                                             floor_k[stacks]]
        on_laid[stacks[lone]] = True
        floor_z[on_laid] = z0 + floor_k[on_laid] * voxel_size
    rooms = room_map.ravel()
    out = RoomHeights(*(np.full(n_rooms, np.nan) for _ in range(3)))
    cell_area = voxel_size ** 2
    order = np.argsort(rooms, kind='stable')
    bounds = np.searchsorted(rooms[order], np.arange(n_rooms + 1))
    for rid in range(n_rooms):
        cells = order[bounds[rid]:bounds[rid + 1]]
        if len(cells) == 0:
            continue
        # where a floor was laid in the room, it is the floor (not the desk tops beside it)
        floors = floor_z[cells[on_laid[cells]]] if on_laid[cells].any() else floor_z[cells]
        floors = floors[np.isfinite(floors)]
        if len(floors) == 0:
            continue
        base = float(np.median(floors))
        out.floor_z[rid] = base
        heights = ceiling_z[cells] - base
        seen = np.isfinite(heights) & (heights >= MIN_CEILING_M)
        if seen.mean() < MIN_CEILING_SHARE:        # no ceiling: a shelf top is not one
            continue
        median = float(np.median(heights[seen]))
        out.height_m[rid] = median
        out.volume_m3[rid] = cell_area * (heights[seen].sum() + median * (~seen).sum())
    return out


def _floor_and_ceiling_voxels(busy: np.ndarray
                              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(nx * ny,) int: each stack's floor voxel, ceiling voxel and lowest busy voxel layer.

    The floor voxel is the top of the stack's lowest busy run, the ceiling voxel the bottom of
    its highest; a stack with one run (or none) has neither (-1). The lowest busy voxel is 0
    for an empty stack.
    """
    nx, ny, nz = busy.shape
    flat = busy.reshape(nx * ny, nz)
    layer = np.arange(nz)
    lowest = np.argmax(flat, axis=1)
    highest = nz - 1 - np.argmax(flat[:, ::-1], axis=1)
    above = ~flat & (layer >= lowest[:, None])      # free voxels over the lowest busy one
    below = ~flat & (layer <= highest[:, None])     # free voxels under the highest
    floor = np.argmax(above, axis=1) - 1
    ceiling = nz - np.argmax(below[:, ::-1], axis=1)
    ok = flat.any(axis=1) & above.any(axis=1) & below.any(axis=1) & (floor < ceiling)
    return np.where(ok, floor, -1), np.where(ok, ceiling, -1), lowest


def _mean_height_in(z: np.ndarray, cell: np.ndarray, k: np.ndarray,
                    layer: np.ndarray) -> np.ndarray:
    """(nx * ny,) float: mean ``z`` of the points in voxel ``layer[c]`` of each cell c (NaN).

    ``cell`` and ``k`` are each point's stack (flat x, y index) and voxel layer.
    """
    inside = k == layer[cell]
    total = np.bincount(cell[inside], weights=z[inside], minlength=len(layer))
    count = np.bincount(cell[inside], minlength=len(layer))
    with np.errstate(invalid='ignore', divide='ignore'):
        mean = total / count
    mean[count == 0] = np.nan
    return mean


TALL_ROOM_M = 6.0
"""Clear height [m] above which the rooms may be in feet (:func:`tall_rooms_warning`)."""


def tall_rooms_warning(height_m: np.ndarray, area_m2: np.ndarray) -> str | None:
    """A one-line warning when the rooms are so high that the coordinates may be in feet.

    Parameters
    ----------
    height_m, area_m2 : (R,) float ndarray
        Clear height [m] (NaN unknown) and floor area [m2] per room.

    Returns
    -------
    str or None
        When even the lower quartile of the rooms' clear heights (rooms counted alike, not by
        area) exceeds ``TALL_ROOM_M``: a cloud in feet, where every room is tall (a 2.5 m room
        reads 8.2 "m", a door's lintel 6.9 "m", and the segmentation goes wrong), or a tall
        hall on its own. A warehouse or a hall with offices, stores or toilets beside it at an
        ordinary height does not warn, however much of the floor the hall holds.
        Centimetres and millimetres are caught earlier, by the size of the voxel grid.
    """
    known = np.isfinite(height_m) & (area_m2 > 0)
    if not known.any():
        return None
    low = float(np.percentile(height_m[known], 25, method='lower'))
    if low <= TALL_ROOM_M:
        return None
    median = float(np.median(height_m[known]))
    return (f'the rooms are {median:.1f} m high (median clear height; three in four over'
            f' {TALL_ROOM_M:.0f} m); if the coordinates are in feet, convert them to metres'
            ' (x 0.3048) and segment again')
