"""Dead-end passages split off the rooms they lead from (ours, after §3.3's growth)."""

from __future__ import annotations

import numpy as np
from scipy import ndimage


def _disk(radius: int) -> np.ndarray:
    """Disk structuring element of ``radius`` cells : (2r+1, 2r+1) bool."""
    y, x = np.mgrid[-radius:radius + 1, -radius:radius + 1]
    return x * x + y * y <= radius * radius + 0.25


def split_dead_end_passages(cells: np.ndarray, labels: np.ndarray, voxel_size: float,
                            width: float, min_length: float, min_cells: int) -> np.ndarray:
    """Make each long dead-end passage narrower than ``width`` leading off a room its own room.

    A corridor stub as narrow as a door has no PF maximum of its own: its PF is a plateau at
    its half width that rises monotonically into the room it leaves, so the merge tree never
    sees it born and the growth hands it to that room. A binary opening of all interior cells
    with a disk of diameter ``width`` keeps the wide space; a room's *core* is its part of it.
    Each connected narrow remainder of a room, at least half as wide as ``width`` (one can walk
    it: not the cavity between the faces of a thick wall), that touches its core in exactly one
    place (a dead end: a strip beside a cupboard touches it along its length or at both ends, a
    door the cores of two rooms), reaches at least ``min_length`` from that contact and is not
    larger than the core becomes a new room. Rooms with no wide part (corridors), or whose wide
    part is a junction smaller than the passage (a corridor that widens at one end), are left as
    they are.

    Parameters
    ----------
    cells : (C, 2) int64
        Cell indices (i, j).
    labels : (C,) int64
        Room per cell, 0..K-1 (-1 allowed).
    voxel_size : float [m]
        Cell edge.
    width : float [m]
        Passages narrower than this are candidates.
    min_length : float [m]
        Least Euclidean distance from the contact the passage must reach.
    min_cells : int
        Least cells of a passage (``min_room_area``).

    Returns
    -------
    (C,) int64 ndarray
        Labels with the passages numbered K, K+1, ...
    """
    out = labels.copy()
    ok = labels >= 0
    if not ok.any():
        return out
    radius = max(1, int(width / 2.0 / voxel_size))
    pad = radius + 2
    i0, j0 = cells.min(axis=0) - pad
    ii, jj = cells[:, 0] - i0, cells[:, 1] - j0
    image = np.full(tuple(cells.max(axis=0) - (i0, j0) + pad + 1), -1, dtype=np.int64)
    image[ii[ok], jj[ok]] = labels[ok]
    cell_at = np.full(image.shape, -1, dtype=np.int64)
    cell_at[ii, jj] = np.arange(len(cells))
    free = cell_at >= 0
    # the wide space, judged against the walls (all interior cells), not against the room's
    # own boundary: a sliver of corridor that a room's growth took is not a passage
    wide = ndimage.binary_opening(free, structure=_disk(radius))
    # and one must walk it: a passage at least half as wide as ``width`` (not the cavity
    # between the two faces of a thick wall)
    walkable = ndimage.binary_opening(free, structure=_disk(max(1, int(width / 4.0 / voxel_size))))
    eight = np.ones((3, 3), dtype=bool)
    next_label = int(labels.max()) + 1
    for room, box in enumerate(ndimage.find_objects(image + 1)):
        if box is None:
            continue
        box = tuple(slice(max(0, b.start - pad), b.stop + pad) for b in box)
        room_mask = image[box] == room
        core = room_mask & wide[box]
        if not core.any():
            continue
        parts, n_parts = ndimage.label(room_mask & ~core, structure=eight)
        for k in range(1, n_parts + 1):
            part = parts == k
            walk = part & walkable[box]
            if walk.sum() < min_cells or part.sum() > core.sum():
                continue    # too small, or the stretch of a corridor beyond a wider junction
            contact = ndimage.binary_dilation(part, structure=eight) & core
            if ndimage.label(contact, structure=eight)[1] != 1:
                continue
            reach = ndimage.distance_transform_edt(~contact)[walk].max() * voxel_size
            if reach < min_length:
                continue
            out[cell_at[box][part]] = next_label    # the part's cells are the room's
            next_label += 1
    return out
