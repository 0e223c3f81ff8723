"""§3.1 Free vs busy space: the vertical busy-free-busy-free-busy morphology."""

from __future__ import annotations

import numpy as np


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
