"""NumPy ``.npy`` point arrays: (N, 3) or (N, >= 3) numeric, or structured with x/y/z fields."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import PointCloudFormatError


def read_npy(path: str | Path) -> np.ndarray:
    """Read points from a ``.npy`` file.

    Parameters
    ----------
    path : str or Path
        An array of shape (N, 3) or (N, K >= 3) of a real numeric dtype (columns 0, 1, 2 are
        x, y, z), or a structured (N,) array with fields ``x``, ``y``, ``z``.  Pickled object
        arrays are refused.

    Returns
    -------
    points : (N, 3) float64 ndarray [m]

    Raises
    ------
    PointCloudFormatError
        When the file is not a NumPy array file or the array has the wrong shape or dtype.
    """
    path = Path(path)
    try:
        array = np.load(path, allow_pickle=False)
    except (ValueError, EOFError, OSError) as exc:
        detail = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise PointCloudFormatError(f'{path}: not a valid .npy array file: {detail}') from None
    if not isinstance(array, np.ndarray):
        raise PointCloudFormatError(f'{path}: expected a .npy array file, got an archive')
    if array.dtype.names is not None:
        return _structured(path, array)
    if array.ndim != 2 or array.shape[1] < 3:
        raise PointCloudFormatError(
            f'{path}: expected an array of shape (N, 3) or (N, >=3), got {array.shape}')
    if not (np.issubdtype(array.dtype, np.integer) or np.issubdtype(array.dtype, np.floating)):
        raise PointCloudFormatError(
            f'{path}: expected a real numeric array, got dtype {array.dtype}')
    return np.ascontiguousarray(array[:, :3], dtype=np.float64)


def _structured(path: Path, array: np.ndarray) -> np.ndarray:
    missing = [axis for axis in 'xyz' if axis not in array.dtype.names]
    if missing or array.ndim != 1:
        raise PointCloudFormatError(
            f'{path}: a structured array needs shape (N,) and fields x, y, z')
    try:
        return np.column_stack([array[axis].astype(np.float64) for axis in 'xyz'])
    except (TypeError, ValueError):
        raise PointCloudFormatError(f'{path}: fields x, y, z must be numeric scalars') from None
