"""§3.1 Free vs busy space: the busy-free-busy-free-busy morphology, and open wall tops."""

from __future__ import annotations

import numpy as np
from scipy import ndimage


def busy_runs(busy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Number the vertical runs of busy voxels in each stack.

    Parameters
    ----------
    busy : (nx, ny, nz) bool ndarray

    Returns
    -------
    run_index : (nx, ny, nz) int32 ndarray
        1-based index, counted upwards, of the busy run a voxel belongs to (0 for free voxels).
    run_count : (nx, ny) int32 ndarray
        Number of busy runs in each stack.
    """
    starts = busy.copy()
    starts[:, :, 1:] &= ~busy[:, :, :-1]
    run_index = np.cumsum(starts, axis=2, dtype=np.int32)
    run_count = run_index[:, :, -1].copy()
    run_index[~busy] = 0
    return run_index, run_count


def vertical_morphology(busy: np.ndarray, max_run: int = 0) -> np.ndarray:
    """Free the central busy voxels of every busy-free-busy-free-busy pattern along z (§3.1).

    A busy run that has a free gap and then busy space both below and above it (it is neither
    the lowest nor the highest busy run of its stack) is clutter inside the room volume (a
    table top, a lamp, a shelf board) and becomes free. Floors, ceilings and walls, which are
    the lowest/highest runs or span the whole stack, stay busy.

    Parameters
    ----------
    busy : (nx, ny, nz) bool ndarray
        Occupancy after voxelization.
    max_run : int
        Only runs of at most this many voxels are freed; 0 frees runs of any length.

    Returns
    -------
    (nx, ny, nz) bool ndarray
        Busy voxels after the morphology.
    """
    run_index, run_count = busy_runs(busy)
    central = busy & (run_index > 1) & (run_index < run_count[:, :, None])
    if max_run > 0 and central.any():
        # run length via a per-stack run id
        nx, ny, nz = busy.shape
        stack = np.arange(nx * ny, dtype=np.int64).reshape(nx, ny)[:, :, None]
        run_id = stack * (nz + 1) + run_index
        lengths = np.bincount(run_id[busy].ravel(), minlength=int(run_id.max()) + 1)
        central &= lengths[run_id] <= max_run
    return busy & ~central


def lowest_layer(mask: np.ndarray) -> np.ndarray:
    """Layer of the lowest True voxel of each stack.

    Parameters
    ----------
    mask : (nx, ny, nz) bool ndarray

    Returns
    -------
    (nx, ny) int64 ndarray
        z index; ``nz`` (above the grid) for a stack with no True voxel.
    """
    return np.where(mask.any(axis=2), np.argmax(mask, axis=2), mask.shape[2])


def highest_layer(mask: np.ndarray) -> np.ndarray:
    """Layer of the highest True voxel of each stack.

    Parameters
    ----------
    mask : (nx, ny, nz) bool ndarray

    Returns
    -------
    (nx, ny) int64 ndarray
        z index; ``nz - 1`` for a stack with no True voxel (callers that need to know test
        ``mask.any(axis=2)``).
    """
    return mask.shape[2] - 1 - np.argmax(mask[:, :, ::-1], axis=2)


def longest_runs(busy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Length and top of the longest vertical busy run of each stack.

    Parameters
    ----------
    busy : (nx, ny, nz) bool ndarray

    Returns
    -------
    length : (nx, ny) int32 ndarray
        Voxels in the longest run (0 for an empty stack).
    top : (nx, ny) int32 ndarray
        Layer of that run's highest voxel (the highest such run on ties; -1 for an empty stack).
    """
    run = np.zeros(busy.shape[:2], dtype=np.int32)
    length = np.zeros(busy.shape[:2], dtype=np.int32)
    top = np.full(busy.shape[:2], -1, dtype=np.int32)
    for z in range(busy.shape[2]):
        run = np.where(busy[:, :, z], run + 1, 0)
        longer = (run >= length) & (run > 0)
        length = np.where(longer, run, length)
        top = np.where(longer, z, top)
    return length, top


def extend_open_wall_tops(busy: np.ndarray, min_run: int, min_share: float = 0.0,
                          reach: int = 2, min_length: int = 0) -> tuple[np.ndarray, int]:
    """Carry walls whose tops were never scanned up to the top of the grid.

    The paper's scans come from terrestrial scanners that see every wall up to the ceiling. A
    lidar with a narrow vertical field of view low on a robot sees the walls near it only up
    to a little above its own height and sees no ceiling there. The free
    voxels above such a wall then join the rooms on both sides, and the anisotropic PF, which
    looks only upwards (§3.2), no longer sees the wall: two rooms become one. A wall does not
    end in mid-air, so a stack whose longest busy run is at least ``min_run`` voxels (a wall,
    a tall cupboard) and whose run top is *open* is made busy from that top to the top of the
    grid. A top is closed when its own stack is busy anywhere above it (a partition or a
    shelf under a scanned ceiling) or when a stack within ``reach`` cells that is not itself
    such a run is busy within one layer of it (the ceiling the wall meets, flat or sloped).
    A terrestrial scan has open tops only where it missed a stretch of wall and the ceiling
    next to it (0.4-1.6 % of the wall stacks of the benchmark's scans); a narrow-field scan has
    them along most walls (63-74 % for a lidar at 0.5-0.8 m, bench/scanners.py). Walls are
    therefore carried up only when at least ``min_share`` of the wall stacks have open tops,
    so a well-observed scan is left exactly as it is.

    Once that gate is open (a narrow-field scan), a wall need not have an open top to be carried
    up: its top only has to be uncovered, when it belongs to a line of wall stacks at least
    ``min_length`` long. Such a lidar hits the far face of a thin wall, and the edges of a door,
    at every height it reaches, and those few stacks beside the wall's top look like the
    ceiling it meets, so the partition between two rooms stays uncarried while the ceiling
    above it was never scanned. A wall that does meet a scanned ceiling loses nothing when
    carried up; a cupboard or a shelf in the middle of a room is a short line, and it is still
    carried up only when its top is open.

    Parameters
    ----------
    busy : (nx, ny, nz) bool ndarray
        Busy voxels after the vertical morphology.
    min_run : int
        Shortest busy run [voxels] taken for a wall; 0 leaves ``busy`` as it is.
    min_share : float in [0, 1]
        Least share of the wall stacks with open tops for any to be carried up.
    reach : int
        Half-width [cells] of the square searched for the ceiling a wall meets.
    min_length : int
        Shortest line of wall stacks [cells] carried up with an uncovered top once the gate is
        open (:func:`wall_line_lengths`); 0 = only open tops are carried.

    Returns
    -------
    busy : (nx, ny, nz) bool ndarray
        ``busy`` itself when nothing is carried up.
    carried : int
        Stacks carried up.
    """
    nz = busy.shape[2]
    if min_run <= 0 or nz < 2:
        return busy, 0
    length, top = longest_runs(busy)
    wall = length >= min_run
    if not wall.any():
        return busy, 0
    highest = highest_layer(busy)           # a wall stack is never empty
    covered = highest > top
    meets = np.zeros(wall.shape, dtype=bool)
    for z in range(nz):                     # one 2D layer at a time: no 3D temporaries
        other = busy[:, :, z] & ~wall
        if other.any():
            near = ndimage.maximum_filter(other, size=2 * reach + 1, mode='constant')
            meets |= near & (np.abs(top - z) <= 1)
    uncovered = wall & ~covered & (top < nz - 1)
    open_top = uncovered & ~meets
    carried = int(open_top.sum())
    if carried == 0 or carried < min_share * int(wall.sum()):
        return busy, 0
    if min_length > 0:
        line, length = wall_line_lengths(wall)
        open_top |= uncovered & (length[line] >= min_length)
        carried = int(open_top.sum())
    above = np.arange(nz, dtype=np.int32)[None, None, :] > top[:, :, None]
    return busy | (open_top[:, :, None] & above), carried


def wall_line_lengths(wall: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The 8-connected lines of wall stacks and the length of each along its main axis.

    The length of a line is that of a uniform bar with the same spread along its principal
    axis, ``sqrt(12 * lambda_max)`` plus one cell, where ``lambda_max`` is the largest
    eigenvalue of the covariance of its cell centres. A row of ``n`` cells measures
    ``sqrt(n**2 - 1) + 1`` (1 for one cell, 14.96 for 14), and a digital line at any angle
    about the distance between its end cells plus one (walls at any angle, no Manhattan
    assumption).

    Parameters
    ----------
    wall : (nx, ny) bool ndarray

    Returns
    -------
    line : (nx, ny) int32 ndarray
        1-based line per wall stack, 0 elsewhere.
    length : (L + 1,) float64 ndarray [cells]
        Length of each line; ``length[0]`` = 0.
    """
    line, n = ndimage.label(wall, structure=np.ones((3, 3), dtype=bool))
    ii, jj = np.nonzero(line)
    lab = line[ii, jj]
    count = np.maximum(np.bincount(lab, minlength=n + 1), 1).astype(np.float64)
    di = ii - (np.bincount(lab, ii, n + 1) / count)[lab]
    dj = jj - (np.bincount(lab, jj, n + 1) / count)[lab]
    sii = np.bincount(lab, di * di, n + 1) / count
    sjj = np.bincount(lab, dj * dj, n + 1) / count
    sij = np.bincount(lab, di * dj, n + 1) / count
    lam = 0.5 * (sii + sjj) + np.sqrt((0.5 * (sii - sjj)) ** 2 + sij ** 2)
    length = np.sqrt(12.0 * lam) + 1.0
    length[0] = 0.0
    return line.astype(np.int32), length
