"""Rooms split along wall lines: our extension after §3.3, from the §3.1 dominant directions.

The PF merge tree separates rooms at saddles, i.e. at openings narrower than the rooms. Two
spaces that meet through an opening wider than about twice the PF cap (2.4 m), or into which
the growth of §3.3 spilled across a wall, come out as one room although a wall line runs
between them: the annotated plans of the field (ipa_room_segmentation, ROSE2) close rooms
along the lines of their walls. This stage finds *wall chains*, collinear runs of wall
columns along the dominant directions dom1 and dom2 of §3.1 with gaps of at most
``wall_line_max_gap`` between them, and splits a room along a chain when

* the room lies on both sides of the chain, and along the chain it is mostly wall: the wall
  positions, with the room on both sides within ``wall_max_thickness``, make at least
  ``wall_line_share`` of the positions where the room lies on both sides;
* there is wall of at least ``wall_line_min_length`` and an opening one can walk through (at
  least half of ``passage_width``) in it: the two parts meet through the chain's gaps, not
  around its ends;
* cutting the room along the chain leaves at least two parts of ``remote_min_area`` or more.

Splits are made one at a time, the chain with the largest wall share first, until no chain
qualifies. The cells of the chain and the small pieces go to the nearest part.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from .free_space import longest_runs


@dataclass(frozen=True)
class WallChain:
    """Collinear wall runs, as a digital line segment on the grid's x/y cells.

    Attributes
    ----------
    normal : (2,) float ndarray
        Unit normal of the line (a dominant direction) in cell coordinates.
    offset : float [cells]
        The line is ``{c : |c . normal - offset| < 1/2 * max|normal|}``.
    start, stop : float [cells]
        Extent along the line direction ``(-normal[1], normal[0])``.
    """

    normal: np.ndarray
    offset: float
    start: float
    stop: float

    def cells(self, offsets, shape: tuple[int, int], spacing: float = 1.0):
        """Cells of the chain's parallels at ``offsets`` [cells] from it.

        Returns
        -------
        ij : (len(offsets), P, 2) int64 ndarray
            Cell per offset and position along the chain (clipped to ``shape``).
        inside : (len(offsets), P) bool ndarray
            Whether the position lies on the grid.
        """
        t = np.array([-self.normal[1], self.normal[0]])
        along = np.arange(self.start, self.stop + 1e-9, spacing)
        off = self.offset + np.asarray(offsets, dtype=np.float64)
        pts = off[:, None, None] * self.normal + along[None, :, None] * t
        ij = np.round(pts).astype(np.int64)
        inside = ((ij[..., 0] >= 0) & (ij[..., 0] < shape[0]) & (ij[..., 1] >= 0)
                  & (ij[..., 1] < shape[1]))
        return np.clip(ij, 0, np.asarray(shape) - 1), inside

    def mask(self, shape: tuple[int, int]) -> np.ndarray:
        """(nx, ny) bool: the chain three cells wide (it then blocks 4-connected paths)."""
        ij, inside = self.cells((-1, 0, 1), shape, spacing=0.5)
        out = np.zeros(shape, dtype=bool)
        out[ij[inside][:, 0], ij[inside][:, 1]] = True
        return out


def wall_columns(busy: np.ndarray, voxel_size: float, min_height: float) -> np.ndarray:
    """Stacks (nx, ny) bool whose longest busy run is at least ``min_height`` [m] (walls).

    Parameters
    ----------
    busy : (nx, ny, nz) bool ndarray
    voxel_size : float [m]
    min_height : float [m]
    """
    length, _ = longest_runs(busy)
    return length * voxel_size >= min_height


def wall_chains(walls: np.ndarray, directions: np.ndarray, voxel_size: float,
                min_length: float, max_gap: float) -> list[WallChain]:
    """Chains of wall runs along each dominant direction (§3.1).

    For every normal ``n`` of ``directions`` and every offset ``k`` (in cells), the wall cells
    within one cell of the line ``c . n = k`` are ordered along it; runs of at least
    ``min_length`` (gaps of at most one cell) are kept, and consecutive runs at most
    ``max_gap`` apart join into one chain. A wall that bends by a cell, as a SLAM map's walls
    do, stays one chain.

    Parameters
    ----------
    walls : (nx, ny) bool ndarray
    directions : (D, 3) or (D, 2) float ndarray
        Horizontal unit vectors (wall normals), e.g. dom1 and dom2.
    voxel_size : float [m]
    min_length, max_gap : float [m]

    Returns
    -------
    list of WallChain
    """
    ii, jj = np.nonzero(walls)
    xy = np.stack([ii, jj], axis=1).astype(np.float64)
    chains: list[WallChain] = []
    if len(xy) == 0:
        return chains
    min_cells = min_length / voxel_size
    gap_cells = max_gap / voxel_size
    for direction in np.asarray(directions, dtype=np.float64):
        n = direction[:2] / np.linalg.norm(direction[:2])
        t = np.array([-n[1], n[0]])
        step = max(abs(t[0]), abs(t[1]))        # spacing along the line of a digital line
        k0 = np.round(xy @ n).astype(np.int64)
        a0 = xy @ t
        k = np.concatenate([k0 - 1, k0, k0 + 1])
        a = np.concatenate([a0, a0, a0])
        order = np.lexsort((a, k))
        k, a = k[order], a[order]
        bounds = np.r_[0, np.nonzero(np.diff(k))[0] + 1, len(k)]
        for lo, hi in zip(bounds[:-1], bounds[1:]):
            chains.extend(WallChain(n, float(k[lo]), c0, c1)
                          for c0, c1 in _runs_to_chains(a[lo:hi], step, min_cells, gap_cells))
    return chains


def _runs_to_chains(along: np.ndarray, step: float, min_cells: float,
                    gap_cells: float) -> list[tuple[float, float]]:
    """Sorted positions (P,) along one line -> (start, stop) of its chains [cells]."""
    breaks = np.nonzero(np.diff(along) > 1.5 / step)[0]
    r0 = along[np.r_[0, breaks + 1]]
    r1 = along[np.r_[breaks, len(along) - 1]]
    long = (r1 - r0) / step + 1 >= min_cells
    r0, r1 = r0[long], r1[long]
    out = []
    if len(r0) == 0:
        return out
    c0, c1 = r0[0], r1[0]
    for x0, x1 in zip(r0[1:], r1[1:]):
        if (x0 - c1) / step <= gap_cells:
            c1 = x1
        else:
            out.append((c0, c1))
            c0, c1 = x0, x1
    out.append((c0, c1))
    return out


def chain_contact(room_map: np.ndarray, walls: np.ndarray, chain: WallChain, label: int,
                  reach: int) -> tuple[int, int]:
    """Wall and open positions of ``chain`` with room ``label`` on both of its sides.

    At each position along the chain (one cell apart), the chain three cells wide holds a wall
    or not. Its sides are the first cells beyond it, on either side, that are not walls
    (looking at most ``reach`` cells past it). A position counts when both sides belong to
    ``label``: as *wall* when the chain holds a wall there, as *open* when its centre cell
    belongs to ``label`` (the room passes through the line).

    Parameters
    ----------
    room_map : (nx, ny) int ndarray
        Room per cell, -1 outside.
    walls : (nx, ny) bool ndarray
    chain : WallChain
    label : int
    reach : int [cells]

    Returns
    -------
    wall, open : int
        Numbers of positions (one cell each).
    """
    shape = room_map.shape
    band, inside = chain.cells((-1, 0, 1), shape)
    on_wall = (walls[band[..., 0], band[..., 1]] & inside).any(axis=0)
    centre = band[1]
    passes = (room_map[centre[:, 0], centre[:, 1]] == label) & inside[1] & ~on_wall
    both = _side_is(room_map, walls, chain, label, reach, 1) & \
        _side_is(room_map, walls, chain, label, reach, -1)
    return int((on_wall & both).sum()), int((passes & both).sum())


def _side_is(room_map: np.ndarray, walls: np.ndarray, chain: WallChain, label: int,
             reach: int, sign: int) -> np.ndarray:
    """(P,) bool: the first non-wall cell on side ``sign`` of the chain belongs to ``label``."""
    ij, inside = chain.cells(sign * np.arange(2, 2 + reach), room_map.shape)
    lab = np.where(inside, room_map[ij[..., 0], ij[..., 1]], -1)
    wall = walls[ij[..., 0], ij[..., 1]] & inside & (lab < 0)
    first = np.argmax(~wall, axis=0)             # first cell that is not a wall
    cols = np.arange(ij.shape[1])
    return (~wall[first, cols]) & (lab[first, cols] == label)


def split_along_wall_lines(room_map: np.ndarray, walls: np.ndarray, chains: list[WallChain],
                           voxel_size: float, min_share: float, min_wall: float,
                           min_opening: float, reach: float, min_area: float) -> np.ndarray:
    """Split rooms along the wall chains that run through them (see the module docstring).

    Parameters
    ----------
    room_map : (nx, ny) int ndarray
        Room per cell, -1 outside.
    walls : (nx, ny) bool ndarray
        Wall columns outside every room (:func:`wall_columns`).
    chains : list of WallChain
    voxel_size : float [m]
    min_share : float
        Least share of wall among the chain's positions with the room on both sides.
    min_wall, min_opening : float [m]
        Least wall and least opening of the room along the chain.
    reach : float [m]
        How thick a wall may be (how far the sides are looked for).
    min_area : float [m2]
        Least area of each of two parts.

    Returns
    -------
    (nx, ny) int32 ndarray
        Room per cell; new rooms get ids above the largest one.
    """
    room = np.asarray(room_map).astype(np.int64).copy()
    s = voxel_size
    reach_cells = max(1, int(round(reach / s)))
    area_cells = max(1, int(round(min_area / s ** 2)))
    chain_cells = [np.flatnonzero(chain.mask(room.shape)) for chain in chains]
    while True:
        areas = np.bincount(room[room >= 0], minlength=1)
        best = None
        for chain, flat in zip(chains, chain_cells):
            for label in np.unique(room.flat[flat]):
                if label < 0 or areas[label] < 2 * area_cells:
                    continue
                wall, opening = chain_contact(room, walls, chain, int(label), reach_cells)
                if (wall * s < min_wall or opening * s < min_opening
                        or wall < min_share * (wall + opening)):
                    continue
                share = wall / (wall + opening)
                if best is not None and share <= best[0]:
                    continue
                cut = _cut(room, int(label), flat)
                if (cut[1] >= area_cells).sum() >= 2:
                    best = (share, int(label), cut)
        if best is None:
            return room.astype(np.int32)
        _, label, (parts, sizes, window) = best
        big = np.nonzero(sizes >= area_cells)[0]
        keep = big[np.argmax(sizes[big])]
        cells = room[window] == label
        new = np.full(cells.shape, -1, dtype=np.int64)
        next_id = room.max() + 1
        for part in big:
            new[parts == part + 1] = label if part == keep else next_id
            next_id += part != keep
        rest = cells & (new < 0)                 # the chain's cells and the small pieces
        _, (ni, nj) = ndimage.distance_transform_edt(new < 0, return_indices=True)
        new[rest] = new[ni[rest], nj[rest]]
        room[window][cells] = new[cells]          # room[window] is a view


def _cut(room: np.ndarray, label: int, chain_flat: np.ndarray):
    """Room ``label`` cut by a chain (flat cell indices), on the room's bounding box.

    Returns
    -------
    parts : 2D int ndarray
        4-connected parts, 1-based, 0 elsewhere (on the window).
    sizes : (K,) int ndarray
        Cells per part (0-based).
    window : tuple of 2 slices
        The room's bounding box in ``room``.
    """
    cells = room == label
    window = ndimage.find_objects(cells.astype(np.int8))[0]
    cut = np.zeros(room.shape, dtype=bool)
    cut.flat[chain_flat] = True
    parts, n = ndimage.label(cells[window] & ~cut[window])
    sizes = np.bincount(parts.ravel(), minlength=n + 1)[1:]
    return parts, sizes, window
