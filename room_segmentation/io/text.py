"""Plain-text point clouds (XYZ, TXT, CSV, PTS): ``x y z`` in the first three columns.

Columns are separated by commas, semicolons or whitespace (detected on the first data line);
blank lines and lines starting with ``#`` are skipped, and one header line (e.g. ``x,y,z`` or
the point count of a PTS file) is allowed before the data.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import PointCloudFormatError


def _is_numeric_row(fields: list[str]) -> bool:
    if len(fields) < 3:
        return False
    try:
        [float(v) for v in fields[:3]]
    except ValueError:
        return False
    return True


def _delimiter(line: str) -> str | None:
    for candidate in (',', ';'):
        if candidate in line:
            return candidate
    return None


def _split(line: str, delimiter: str | None) -> list[str]:
    return [v.strip() for v in line.split(delimiter)] if delimiter else line.split()


def _find_data_start(path: Path) -> tuple[int, str | None]:
    """Number of lines before the first data row, and the column delimiter (None = spaces)."""
    header_seen = False
    with open(path, encoding='utf-8', errors='replace') as stream:
        for n, line in enumerate(stream):
            stripped = line.strip()
            if not stripped or stripped.startswith('#'):
                continue
            delimiter = _delimiter(stripped)
            if _is_numeric_row(_split(stripped, delimiter)):
                return n, delimiter
            if header_seen:
                raise PointCloudFormatError(
                    f'{path}: not a valid point list: line {n + 1} does not start with three '
                    f'numbers x y z: {stripped[:60]!r}')
            header_seen = True
    return -1, None


def read_text(path: str | Path) -> np.ndarray:
    """Read ``x``, ``y``, ``z`` from the first three columns of a text file.

    Parameters
    ----------
    path : str or Path
        A ``.xyz``, ``.txt``, ``.csv`` or ``.pts`` file, one point per line.

    Returns
    -------
    points : (N, 3) float64 ndarray [file units, normally m]
        In file order; (0, 3) when the file holds no data row.

    Raises
    ------
    PointCloudFormatError
        When a data line has fewer than three numeric columns.
    """
    path = Path(path)
    start, delimiter = _find_data_start(path)
    if start < 0:
        return np.empty((0, 3))
    try:
        points = np.loadtxt(path, dtype=np.float64, delimiter=delimiter, comments='#',
                            skiprows=start, usecols=(0, 1, 2), ndmin=2, encoding='utf-8')
    except (ValueError, UnicodeDecodeError) as exc:
        detail = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise PointCloudFormatError(f'{path}: not a valid point list: {detail}') from None
    return points
