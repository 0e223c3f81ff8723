"""Writers of segmentation outputs other than PLY (see :mod:`.ply` for PLY)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .atomic import atomic_path


def write_labels_npy(path: str | Path, labels: np.ndarray) -> None:
    """Write room labels as an int32 ``.npy`` array, atomically.

    Parameters
    ----------
    path : str or Path
        Output file (temporary file in the same folder, then replaced).
    labels : (N,) int
        Room id per input point, -1 = no room.

    Raises
    ------
    ValueError
        When ``labels`` is not a 1-D integer array (nothing is written).
    """
    labels = np.asarray(labels)
    if labels.ndim != 1:
        raise ValueError(f'labels must have shape (N,), got {labels.shape}')
    if labels.size and not np.issubdtype(labels.dtype, np.integer):
        raise ValueError(f'labels must be integers, got dtype {labels.dtype}')
    with atomic_path(path) as tmp, open(tmp, 'wb') as out:
        np.save(out, labels.astype(np.int32), allow_pickle=False)
