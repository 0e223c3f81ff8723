"""``read_points``: one entry point for every supported point-cloud file, chosen by extension."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np

from .e57 import read_e57
from .errors import PointCloudFormatError
from .las import read_las
from .npy import read_npy
from .pcd import read_pcd
from .ply import read_ply
from .text import read_text

READERS: dict[str, Callable[[Path], np.ndarray]] = {
    '.ply': read_ply,
    '.pcd': read_pcd,
    '.xyz': read_text,
    '.txt': read_text,
    '.csv': read_text,
    '.pts': read_text,
    '.npy': read_npy,
    '.las': read_las,
    '.laz': read_las,
    '.e57': read_e57,
}
"""Lower-case file extension -> reader returning (N, 3) float64 points."""

SUPPORTED_EXTENSIONS = tuple(READERS)


def _check_path(path: Path) -> None:
    if not path.exists():
        raise PointCloudFormatError(f'{path}: no such file')
    if path.is_dir():
        raise PointCloudFormatError(f'{path}: is a directory, expected a point-cloud file')
    if path.suffix.lower() not in READERS:
        supported = ', '.join(ext.lstrip('.').upper() for ext in SUPPORTED_EXTENSIONS)
        suffix = path.suffix or '(none)'
        raise PointCloudFormatError(
            f'{path}: unknown point-cloud extension {suffix} (supported: {supported})')


def read_points(path: str | Path) -> np.ndarray:
    """Read the points of a point-cloud file, choosing the format by the file extension.

    Supported: PLY (ascii, binary little/big endian), PCD (ascii, binary, binary_compressed),
    XYZ/TXT/CSV/PTS (x y z in the first columns), NPY ((N, >=3) numeric), LAS/LAZ and E57
    (every scan, moved into the file's frame by its pose).

    Parameters
    ----------
    path : str or Path
        The file; its extension (case-insensitive) selects the reader.

    Returns
    -------
    points : (N, 3) float64 ndarray [m], N >= 1
        In file order; non-finite coordinates are kept (the pipeline labels them -1).

    Raises
    ------
    PointCloudFormatError
        With a one-line message naming the file: missing file, unknown extension, unreadable
        or corrupt file, wrong shape, or no points.
    """
    path = Path(path)
    _check_path(path)
    try:
        points = READERS[path.suffix.lower()](path)
    except PointCloudFormatError:
        raise
    except OSError as exc:
        raise PointCloudFormatError(f'{path}: cannot read: {exc.strerror or exc}') from None
    except (ValueError, EOFError, UnicodeError) as exc:
        detail = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise PointCloudFormatError(f'{path}: unreadable point-cloud file: {detail}') from None
    if len(points) == 0:
        raise PointCloudFormatError(f'{path}: the file contains no points')
    return np.ascontiguousarray(points, dtype=np.float64)
