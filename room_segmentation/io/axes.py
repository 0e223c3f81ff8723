"""Up-axis conventions: the pipeline wants z up; some scanners and tools write y up."""

from __future__ import annotations

import numpy as np

UP_AXES = ('z', 'y')


def _check(up: str) -> None:
    if up not in UP_AXES:
        raise ValueError(f'up axis must be one of {", ".join(UP_AXES)}, got {up!r}')


def to_z_up(points: np.ndarray, up: str) -> np.ndarray:
    """Rotate points whose ``up`` axis is vertical into the z-up frame of the pipeline.

    For ``up='y'`` this is the right-handed rotation by +90 degrees about x,
    ``(x, y, z) -> (x, -z, y)``, so the input's +y becomes +z.

    Parameters
    ----------
    points : (N, 3) ndarray [m]
    up : {'z', 'y'}

    Returns
    -------
    (N, 3) float64 ndarray [m]
        A new array (a copy for ``up='z'``), rows in the same order.
    """
    _check(up)
    points = np.asarray(points, dtype=np.float64)
    if up == 'z':
        return points.copy()
    return np.column_stack([points[:, 0], -points[:, 2], points[:, 1]])


def from_z_up(points: np.ndarray, up: str) -> np.ndarray:
    """Inverse of :func:`to_z_up`: pipeline (z-up) coordinates back to the input frame.

    Parameters
    ----------
    points : (N, 3) ndarray [m]
    up : {'z', 'y'}

    Returns
    -------
    (N, 3) float64 ndarray [m]
    """
    _check(up)
    points = np.asarray(points, dtype=np.float64)
    if up == 'z':
        return points.copy()
    return np.column_stack([points[:, 0], points[:, 2], -points[:, 1]])


def box_from_z_up(bbox_min: np.ndarray, bbox_max: np.ndarray, up: str
                  ) -> tuple[np.ndarray, np.ndarray]:
    """An axis-aligned box (3,), (3,) [m] of the z-up frame expressed in the input frame."""
    corners = from_z_up(np.stack([bbox_min, bbox_max]), up)
    return corners.min(axis=0), corners.max(axis=0)
