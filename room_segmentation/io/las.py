"""LAS and LAZ point clouds via laspy (LAZ decompression by the lazrs backend)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import PointCloudFormatError


def read_las(path: str | Path) -> np.ndarray:
    """Read the scaled coordinates of a LAS/LAZ file.

    Parameters
    ----------
    path : str or Path
        A ``.las`` or ``.laz`` file (any point format, LAS 1.0 - 1.4).

    Returns
    -------
    points : (N, 3) float64 ndarray [file units, normally m]
        ``X * scale + offset`` per axis, in file order.

    Raises
    ------
    PointCloudFormatError
        When laspy cannot read the file.
    """
    import laspy

    path = Path(path)
    try:
        las = laspy.read(path)
        return np.column_stack([np.asarray(las.x, dtype=np.float64),
                                np.asarray(las.y, dtype=np.float64),
                                np.asarray(las.z, dtype=np.float64)])
    except OSError:
        raise
    except Exception as exc:  # laspy raises many types (LaspyException, ValueError, struct)
        detail = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        kind = 'LAZ' if path.suffix.lower() == '.laz' else 'LAS'
        raise PointCloudFormatError(f'{path}: not a valid {kind} file: {detail}') from None
