"""Storeys: the floor levels of a multi-storey cloud (a guard in front of §3.1).

The paper segments one storey: §3.1's vertical morphology frees every busy run between the
lowest and the highest one of a stack, so the slab between two storeys becomes free space and
§3.3 clusters the stacked rooms of both storeys together.  This module finds the storeys so
that the pipeline can refuse such a cloud with a clear message or segment one chosen storey.

A storey shows in the occupancy grid as room-high free runs stacked in the same stacks: a
stack through two storeys has a free run of at least ``min_height`` above the lower floor,
a busy slab, and another such run above it.  Table tops, shelves or a step in the floor do
not produce a second room-high run in the same stack; a mezzanine does, and is a storey when
it covers at least ``min_share`` of the building's footprint. Where an upper storey overhangs
the storeys below, its floor has nothing under it; those of its runs count too
(:func:`_overhanging_floors`), unless the free space of a floor below reaches them from the
side, as a hall's air reaches the top of a solid block standing in it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Storeys:
    """The storeys found in a cloud, lowest first.

    Attributes
    ----------
    floors : (K,) float ndarray [m]
        Height of each storey's floor surface (the bottom of its free space).
    splits : (K - 1,) float ndarray [m]
        Heights separating storey k (below) from storey k + 1 (above), inside the slab.
    """

    floors: np.ndarray
    splits: np.ndarray

    @property
    def count(self) -> int:
        return len(self.floors)

    def index_of(self, z: np.ndarray) -> np.ndarray:
        """Storey index (0 = lowest) of heights ``z`` : (N,) [m] -> (N,) int."""
        return np.searchsorted(self.splits, np.asarray(z, dtype=np.float64), side='right')


LATERAL_MAX_SHARE = 0.25
"""A patch of runs with nothing under their floor is no overhanging storey when the free space
of a floor below reaches this share of its edge stacks from the side. A block's top is reached
along all of its open sides (a block in a corner: half its edge); an upper floor only through
its holes (0.4 % of the edge of the overhanging half of the shifted synthetic_02, whose floor
the scan missed in a few stacks)."""

MIN_OVERHANG_AREA = 4.0
"""Least area [m2] of a patch of overhanging floor: the floor of a small room. Where the scan
saw a ceiling but not the floor under it, the ceiling is a stack's lowest busy run too; such
patches are 2 m2 or less on the benchmark scans (stacked on copies of themselves, they
would add to the void over low rooms beside a tall one, docs/method.md, "Storeys")."""


def _storey_run_starts(occupied: np.ndarray,
                       min_run: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Count, per level, the stacks starting a room-high free run there.

    Also count those of the runs that lie above another room-high run of the same stack, and
    those that start on the stack's lowest busy run (nothing under their floor but busy
    voxels: the ground floor, or an upper storey where it overhangs the storeys below).

    Parameters
    ----------
    occupied : (nx, ny, nz) bool ndarray
        Voxels holding points (before the vertical morphology, which would free the slab).
    min_run : int
        Room height [voxels].

    Returns
    -------
    starts : (nz,) int64 ndarray
        Stacks whose room-high free run starts at each level (bounded by busy voxels below
        and above: the empty grid above a low roof is no storey).
    stacked : (nz,) int64 ndarray
        The part of ``starts`` with another room-high run lower in the same stack.
    lowest_level : (nx, ny) int32 ndarray
        Per stack, the level of the room-high run that starts on the stack's lowest busy run
        (no free voxel between its floor and the bottom of the stack's points); -1 where the
        run above the lowest busy run is not room-high or has no ceiling.
    """
    nx, ny, nz = occupied.shape
    starts = np.zeros(nz, dtype=np.int64)
    stacked = np.zeros(nz, dtype=np.int64)
    lowest_level = np.full((nx, ny), -1, dtype=np.int32)
    level = np.arange(nz, dtype=np.int32)
    chunk = max(1, 4_000_000 // max(1, ny * nz))
    for i0 in range(0, nx, chunk):
        busy = occupied[i0:i0 + chunk]
        # index of the nearest busy voxel at or above each voxel (nz = none)
        above = np.where(busy, level, nz).astype(np.int32)
        above = np.minimum.accumulate(above[:, :, ::-1], axis=2)[:, :, ::-1]
        start = np.zeros(busy.shape, dtype=bool)
        start[:, :, 1:] = busy[:, :, :-1] & ~busy[:, :, 1:]
        first = start & (np.cumsum(start, axis=2) == 1)          # the top of the lowest run
        start &= ((above - level) >= min_run) & (above < nz)     # under a ceiling
        lower = np.cumsum(start, axis=2) - start
        starts += start.sum(axis=(0, 1))
        stacked += (start & (lower > 0)).sum(axis=(0, 1))
        on_lowest = start & first
        lowest_level[i0:i0 + chunk] = np.where(on_lowest.any(axis=2), on_lowest.argmax(axis=2),
                                               -1)
    return starts, stacked, lowest_level


def _overhanging_floors(lowest_level: np.ndarray, occupied: np.ndarray, levels: np.ndarray,
                        voxel_size: float) -> np.ndarray:
    """Count, per level, the stacks where an upper storey's floor overhangs the storeys below.

    Such a stack has nothing under its floor (the outside, or an unscanned void), so its
    room-high run starts on its lowest busy run, high above the ground floor. So does the top of a
    solid block (stacked boxes in a tall hall, whose inside the scan cannot see), but the hall's
    free space reaches the block from the side at the height of its top, and the free space of
    a lower storey never reaches an upper floor so. A patch of such stacks (8-connected, within
    a voxel of one level) counts unless at least :data:`LATERAL_MAX_SHARE` of its edge stacks
    have a stack beside them that is free over the patch's level and the two voxels under it,
    with busy voxels lower down and higher up (the air over a lower storey's roof has nothing
    higher up), and only when it covers at least :data:`MIN_OVERHANG_AREA`.

    Parameters
    ----------
    lowest_level : (nx, ny) int ndarray
        From :func:`_storey_run_starts`.
    occupied : (nx, ny, nz) bool ndarray
    levels : (L,) int ndarray
        The levels looked at (a storey height or more above the ground floor); the stacks
        whose run starts within one level of one of them are counted.
    voxel_size : float [m]

    Returns
    -------
    (nz,) int64 ndarray
    """
    from scipy import ndimage

    nz = occupied.shape[2]
    taken = np.zeros(lowest_level.shape, dtype=bool)
    eight = np.ones((3, 3), dtype=bool)
    for z in levels[levels >= 2]:
        patch = (np.abs(lowest_level - z) <= 1) & (lowest_level >= 0) & ~taken
        if not patch.any():
            continue
        # free space beside the patch at its height, with a floor under it and a roof over it
        lateral = (~patch & occupied[:, :, :z - 2].any(axis=2)
                   & ~occupied[:, :, z - 2:z + 1].any(axis=2)
                   & occupied[:, :, z + 1:].any(axis=2))
        pieces, n = ndimage.label(patch, structure=eight)
        edge = patch & ndimage.binary_dilation(~patch, structure=eight)
        entered = edge & ndimage.binary_dilation(lateral, structure=eight)
        share = (np.bincount(pieces[entered], minlength=n + 1)
                 / np.maximum(1, np.bincount(pieces[edge], minlength=n + 1)))
        area = np.bincount(pieces.ravel(), minlength=n + 1) * voxel_size ** 2
        keep = (share < LATERAL_MAX_SHARE) & (area >= MIN_OVERHANG_AREA)
        keep[0] = False
        taken |= keep[pieces]
    return np.bincount(lowest_level[taken], minlength=nz).astype(np.int64)


def _peak_near(counts: np.ndarray, z: int) -> int:
    """The level within one of ``z`` where ``counts`` (per level) is highest (ties: lowest)."""
    lo = max(0, z - 1)
    return lo + int(np.argmax(counts[lo:z + 2]))


def find_storeys(points: np.ndarray, occupied: np.ndarray, z0: float, voxel_size: float,
                 min_height: float, min_share: float) -> Storeys:
    """The storeys of a cloud.

    Parameters
    ----------
    points : (N, 3) float ndarray [m]
        The finite points (their heights place each split inside its slab).
    occupied : (nx, ny, nz) bool ndarray
        Voxels holding points, of the grid whose lowest level starts at ``z0``.
    z0 : float [m]
        Height of the grid's bottom.
    voxel_size : float [m]
    min_height : float [m]
        Least clear height of a storey (free run from floor to ceiling).
    min_share : float
        A level is an upper storey's floor when the stacked runs starting there (within one
        voxel), with the overhanging ones (:func:`_overhanging_floors`), number at least this
        share of the footprint's stacks; the ground floor is the lowest level where runs on
        the stacks' lowest busy run start in this share.

    Returns
    -------
    Storeys
        One storey (no splits) when the cloud is a single storey.
    """
    min_run = max(2, int(np.ceil(min_height / voxel_size)))
    starts, stacked, lowest_level = _storey_run_starts(occupied, min_run)
    footprint = int(np.count_nonzero(occupied.any(axis=2) & ~occupied.all(axis=2)))
    three = np.ones(3, dtype=np.int64)
    # the ground floor: the lowest level where runs on the stacks' lowest busy run start in
    # min_share of the footprint; else the level most runs with none below them start at
    on_lowest = lowest_level >= 0
    lowest = np.bincount(lowest_level[on_lowest], minlength=len(starts))
    ground_floors = np.flatnonzero(np.convolve(lowest, three, mode='same')
                                   >= max(1.0, min_share * footprint))
    ground = starts - stacked                      # runs with no room-high run below them
    if len(ground_floors):
        floor_level = _peak_near(lowest, int(ground_floors[0]))
    else:
        floor_level = int(np.argmax(ground)) if ground.any() else 0
    # an upper storey's floor: runs over another room-high run, and, a storey height or more
    # above the ground floor, runs with nothing under their floor (where it overhangs)
    high = np.arange(len(starts)) >= floor_level + min_run
    rough = np.convolve(stacked + np.where(high, lowest, 0), three, mode='same')
    looked_at = np.flatnonzero(high & (rough >= min_share * footprint))
    upper = stacked + _overhanging_floors(lowest_level, occupied, looked_at, voxel_size)
    window = np.convolve(upper, three, mode='same')
    levels = []
    for z in np.argsort(-window, kind='stable'):
        if footprint == 0 or window[z] < min_share * footprint:
            break
        z = _peak_near(upper, int(z))
        if all(abs(z - lv) >= min_run for lv in levels + [floor_level]):
            levels.append(z)
    levels.sort()
    floors = [z0 + floor_level * voxel_size] + [z0 + lv * voxel_size for lv in levels]
    # the upper floor's surface is in voxel lv - 1; the slab and the lower ceiling below it
    splits = [_slab_split(points[:, 2], z0 + (lv - 3) * voxel_size, z0 + lv * voxel_size,
                          z0 + (lv - 1) * voxel_size) for lv in levels]
    return Storeys(np.asarray(floors, dtype=np.float64), np.asarray(splits, dtype=np.float64))


def _slab_split(z: np.ndarray, low: float, high: float, floor_low: float,
                bin_size: float = 0.02) -> float:
    """Return the height [m] separating two storeys.

    The upper storey's floor surface is the highest dense 2 cm of height in [floor_low, high]
    (its floor voxel); the lower storey's ceiling is the next band below it, down to ``low``, that
    is at least a tenth as dense (walls are far sparser than a floor or a ceiling).  The split
    lies halfway between the two; without a ceiling band, just under the floor. But when at
    least three empty bins lie together under the floor band (and over the ceiling band, if
    any), the split is the middle of the highest such stretch: the slab the scan has no points
    of. A sloped ceiling makes no dense band, and a floor's sparse lowest points must not fall
    to the storey below.
    """
    edges = np.arange(low, high + bin_size, bin_size)
    counts, _ = np.histogram(z[(z >= low) & (z <= high)], bins=edges)
    first_floor_bin = max(0, int(np.searchsorted(edges, floor_low, side='right')) - 1)
    top = counts[first_floor_bin:]
    if len(top) == 0 or top.max() == 0:
        return float(floor_low)
    # the highest dense band of the floor voxel (a thin slab puts the ceiling below in it too)
    surface = first_floor_bin + int(np.flatnonzero(top >= 0.3 * top.max())[-1])
    dense = counts >= 0.1 * max(1, counts[surface])
    bottom = surface
    while bottom > 0 and dense[bottom - 1]:
        bottom -= 1
    ceiling = np.flatnonzero(dense[:bottom])
    above_ceiling = ceiling[-1] + 1 if len(ceiling) else 0
    gap = _highest_empty_stretch(counts[above_ceiling:surface], 3)
    if gap is not None:
        return float(0.5 * (edges[above_ceiling + gap[0]] + edges[above_ceiling + gap[1]]))
    if len(ceiling) == 0:
        return float(edges[bottom] - 0.5 * bin_size)
    return float(0.5 * (edges[ceiling[-1] + 1] + edges[bottom]))


def _highest_empty_stretch(counts: np.ndarray, min_bins: int) -> tuple[int, int] | None:
    """Bins [first, last) of the highest run of at least ``min_bins`` zeros in ``counts``."""
    empty = np.concatenate([[False], counts == 0, [False]])
    change = np.flatnonzero(np.diff(empty.astype(np.int8)))
    runs = [(a, b) for a, b in zip(change[0::2], change[1::2]) if b - a >= min_bins]
    return (int(runs[-1][0]), int(runs[-1][1])) if runs else None
