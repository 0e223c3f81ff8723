"""Helpers for sets of 2D cells (the vertical stacks of §3.2/3.3): neighbours and graphs."""

from __future__ import annotations

import numpy as np
from scipy import sparse

EIGHT_NEIGHBOURS = ((1, 0), (0, 1), (1, 1), (1, -1))
"""Half of the 8-neighbourhood; each undirected pair is produced once."""


def neighbour_pairs(cells: np.ndarray, offsets=EIGHT_NEIGHBOURS
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (a, b) of cells that are neighbours by one of ``offsets``.

    Parameters
    ----------
    cells : (C, 2) int ndarray
        Unique cell indices (i, j) >= 0.
    offsets : sequence of (di, dj)

    Returns
    -------
    a, b : (E,) int64 ndarray
        Row indices into ``cells``; each unordered pair appears once.
    """
    if len(cells) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    width = int(cells[:, 1].max()) + 3
    key = (cells[:, 0].astype(np.int64) + 1) * width + cells[:, 1] + 1
    order = np.argsort(key)
    sorted_key = key[order]
    a_all, b_all = [], []
    for di, dj in offsets:
        nkey = key + di * width + dj
        pos = np.minimum(np.searchsorted(sorted_key, nkey), len(cells) - 1)
        found = sorted_key[pos] == nkey
        a_all.append(np.nonzero(found)[0])
        b_all.append(order[pos[found]])
    return np.concatenate(a_all), np.concatenate(b_all)


def symmetric_graph(n: int, a: np.ndarray, b: np.ndarray, w: np.ndarray) -> sparse.csr_matrix:
    """A symmetric sparse (n, n) matrix with weight ``w`` on edges (a, b) and (b, a)."""
    return sparse.coo_matrix(
        (np.concatenate([w, w]), (np.concatenate([a, b]), np.concatenate([b, a]))),
        shape=(n, n)).tocsr()
