"""One colour per room, shared by the PLY writer, the room-map picture and the ROS node.

Room ``k`` gets hue ``k * (golden ratio - 1)`` (mod 1), so consecutive ids are about 137 degrees
of hue apart and no two of the first few hundred ids coincide; saturation and value cycle
through three levels so ids with similar hues still differ in lightness.  Unlabelled (-1)
is mid grey, which no room colour comes close to (every room colour has saturation >= 0.6).
"""

from __future__ import annotations

import numpy as np

UNLABELLED_GREY = np.array([128, 128, 128], dtype=np.uint8)
"""Colour of label -1 (no room)."""

_GOLDEN = 0.6180339887498949
_SATURATION = np.array([0.85, 0.65, 1.0])
_VALUE = np.array([0.95, 0.80, 0.70])


def _hsv_to_rgb(h: np.ndarray, s: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(M,) hue, saturation, value in [0, 1] -> (M, 3) float RGB in [0, 1]."""
    i = np.floor(h * 6.0).astype(np.int64) % 6
    f = h * 6.0 - np.floor(h * 6.0)
    p, q, t = v * (1 - s), v * (1 - s * f), v * (1 - s * (1 - f))
    table = np.stack([
        np.stack([v, t, p], 1), np.stack([q, v, p], 1), np.stack([p, v, t], 1),
        np.stack([p, q, v], 1), np.stack([t, p, v], 1), np.stack([v, p, q], 1)])
    return table[i, np.arange(len(h))]


def room_colours(room_ids: np.ndarray) -> np.ndarray:
    """Deterministic colour of each room id.

    Parameters
    ----------
    room_ids : (M,) int
        Room ids (>= 0) or -1 for no room; any other negative id is also grey.

    Returns
    -------
    colours : (M, 3) uint8
        RGB per id; grey (128, 128, 128) for negative ids.
    """
    ids = np.asarray(room_ids).astype(np.int64).ravel()
    unique, inverse = np.unique(ids, return_inverse=True)  # few rooms, many points
    return _colours_of_unique(unique)[inverse.ravel()]


def _colours_of_unique(ids: np.ndarray) -> np.ndarray:
    colours = np.empty((len(ids), 3), dtype=np.uint8)
    labelled = ids >= 0
    k = ids[labelled]
    hue = (k * _GOLDEN) % 1.0
    rgb = _hsv_to_rgb(hue, _SATURATION[k % 3], _VALUE[(k // 3) % 3])
    colours[labelled] = np.round(rgb * 255.0).astype(np.uint8)
    colours[~labelled] = UNLABELLED_GREY
    return colours
