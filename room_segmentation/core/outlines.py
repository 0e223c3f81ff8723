"""Room outlines: the boundary of each room's cells on the 2D room map, as polygons.

Not a stage of the paper: the room map of §3.3 (one cell per voxel stack) traced into the
polygons a floor plan, a GIS or a facility-management tool reads. By default the polygons follow
the cell edges exactly, so their area is the room's ``area_m2`` and a cell centre lies inside
them iff the cell is the room's. With a tolerance (:func:`label_polygons`), each stretch of
boundary between two rooms (or a room and no room) is simplified once, by Douglas-Peucker, so
that a wall at 30 deg is one edge instead of a staircase of cell steps, and the neighbours of a
shared wall keep the same edge: no gap, no overlap, no crossing (a stretch whose simplification
would cross another is kept exact).
"""

from __future__ import annotations

import numpy as np

Ring = np.ndarray
"""(K, 2) float64 corners of a closed ring, the first not repeated at the end."""


def cell_rings(mask: np.ndarray) -> list[Ring]:
    """Every boundary ring of the cells of ``mask``, the mask on the left of each.

    Cells are 4-connected: two cells that touch only at a corner are in two rings, as they
    are two regions on the room map (the ring takes the left turn at such a corner).

    Parameters
    ----------
    mask : (nx, ny) bool ndarray
        Cell (i, j) spans [i, i + 1] x [j, j + 1] in corner units (x along i, y along j).

    Returns
    -------
    list of (K, 2) float64 ndarray
        Corners in corner units, collinear corners dropped. Outer boundaries run
        counter-clockwise (positive :func:`ring_area`), the boundaries of holes clockwise.
    """
    return [_without_collinear(ring) for ring in _trace_rings(mask)]


def _trace_rings(mask: np.ndarray) -> list[Ring]:
    """The rings of :func:`cell_rings` with every corner they pass (unit steps), int-valued."""
    edges = _boundary_edges(np.asarray(mask, dtype=bool))
    outgoing: dict[tuple[int, int], list[int]] = {}
    for k, (x, y) in enumerate(edges[:, :2].tolist()):
        outgoing.setdefault((x, y), []).append(k)
    used = np.zeros(len(edges), dtype=bool)
    rings = []
    for first in range(len(edges)):
        if used[first]:
            continue
        corners = []
        k = first
        while not used[k]:                          # until it is back at its first edge
            used[k] = True
            x, y, dx, dy = (int(v) for v in edges[k])
            corners.append((x, y))
            k = _next_edge(outgoing[(x + dx, y + dy)], edges, dx, dy)
        rings.append(np.asarray(corners, dtype=np.float64))
    return rings


def _boundary_edges(mask: np.ndarray) -> np.ndarray:
    """(E, 4) int64 directed unit edges (x, y, dx, dy) between mask and non-mask cells.

    Each runs counter-clockwise around the mask cell it bounds (the cell on its left): the
    bottom edge of cell (i, j) rightwards from (i, j), its right edge upwards from
    (i + 1, j), its top edge leftwards from (i + 1, j + 1), its left edge downwards from
    (i, j + 1).
    """
    padded = np.pad(mask, 1, constant_values=False)
    inside = padded[1:-1, 1:-1]
    parts = []
    for (di, dj), (ox, oy), (dx, dy) in (((0, -1), (0, 0), (1, 0)), ((1, 0), (1, 0), (0, 1)),
                                         ((0, 1), (1, 1), (-1, 0)), ((-1, 0), (0, 1), (0, -1))):
        neighbour = padded[1 + di:padded.shape[0] - 1 + di, 1 + dj:padded.shape[1] - 1 + dj]
        i, j = np.nonzero(inside & ~neighbour)
        parts.append(np.column_stack([i + ox, j + oy, np.full_like(i, dx), np.full_like(i, dy)]))
    return np.concatenate(parts).astype(np.int64) if parts else np.zeros((0, 4), np.int64)


def _next_edge(candidates: list[int], edges: np.ndarray, dx: int, dy: int) -> int:
    """The edge leaving the corner after an edge along (dx, dy).

    One leaves most corners; two leave a corner where cells pinch (touch only there), and the
    left turn keeps the ring around the cells it came along.
    """
    if len(candidates) > 1:
        for k in candidates:
            if (edges[k, 2], edges[k, 3]) == (-dy, dx):
                return k
    return candidates[0]


def _without_collinear(corners: np.ndarray) -> np.ndarray:
    """``corners`` of a closed ring without the corners where it runs straight on."""
    return corners[turns(corners)]


def turns(corners: np.ndarray) -> np.ndarray:
    """(K,) bool: where the closed ring ``corners`` (K, 2) turns (does not run straight on)."""
    before = corners - np.roll(corners, 1, axis=0)
    after = np.roll(corners, -1, axis=0) - corners
    return before[:, 0] * after[:, 1] - before[:, 1] * after[:, 0] != 0


def ring_area(ring: Ring) -> float:
    """Signed area of a ring : (K, 2) (shoelace), positive counter-clockwise [its units^2]."""
    ring = np.asarray(ring, dtype=np.float64)
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def cell_polygons(mask: np.ndarray) -> list[list[Ring]]:
    """The polygons of the cells of ``mask``: each an outer ring, then the rings of its holes.

    Parameters
    ----------
    mask : (nx, ny) bool ndarray

    Returns
    -------
    list of list of (K, 2) float64 ndarray
        One entry per 4-connected region, in corner units: ``[outer (counter-clockwise),
        hole, ... (clockwise)]``, the largest region first. The orientation is that of
        GeoJSON (RFC 7946, 3.1.6).
    """
    return _polygons(mask, cell_rings)


def _polygons(mask: np.ndarray, trace) -> list[list[Ring]]:
    """:func:`cell_polygons` with the rings that ``trace(mask)`` gives (turns only or all)."""
    from scipy import ndimage

    mask = np.asarray(mask, dtype=bool)
    region, _ = ndimage.label(mask)                 # 4-connected, as the rings are
    polygons: dict[int, list[Ring]] = {}
    holes = []
    for ring in trace(mask):
        owner = int(region[tuple(_cell_left_of_first_edge(ring))])
        if ring_area(ring) > 0:
            polygons.setdefault(owner, []).insert(0, ring)
        else:
            holes.append((owner, ring))
    for owner, ring in holes:
        polygons.setdefault(owner, []).append(ring)
    return sorted(polygons.values(), key=lambda rings: -ring_area(rings[0]))


def _cell_left_of_first_edge(ring: Ring) -> np.ndarray:
    """(i, j) of the mask cell on the left of a ring's first edge: the region it bounds."""
    start, end = ring[0], ring[1]
    step = (end - start) / np.abs(end - start).max()
    centre = start + 0.5 * step + 0.5 * np.array([-step[1], step[0]])
    return np.floor(centre).astype(np.int64)


def label_polygons(label_map: np.ndarray,
                   tolerance: float = 0.0) -> dict[int, list[list[Ring]]]:
    """:func:`cell_polygons` of every label >= 0 of a label map, each traced in its own box.

    Parameters
    ----------
    label_map : (nx, ny) int ndarray
        A label per cell (the room map), -1 for none.
    tolerance : float [cells]
        0: the exact cell outlines. Above 0: every stretch of boundary between two labels is
        simplified once, within this distance of its cell corners
        (:func:`.outline_simplification.simplify_polygons`), so that neighbouring labels share
        their edges; the polygons then no longer enclose exactly the label's cells.

    Returns
    -------
    dict of int -> list of list of (K, 2) float64 ndarray
        Label -> its polygons in corner units of ``label_map`` (not of the box).
    """
    from scipy import ndimage

    label_map = np.asarray(label_map)
    out: dict[int, list[list[Ring]]] = {}
    if not (label_map >= 0).any():
        return out
    trace = cell_rings if tolerance <= 0 else _trace_rings
    boxes = ndimage.find_objects(np.where(label_map >= 0, label_map + 1, 0))
    for label, box in enumerate(boxes):
        if box is None:
            continue
        offset = np.array([box[0].start, box[1].start], dtype=np.float64)
        out[label] = [[ring + offset for ring in rings]
                      for rings in _polygons(label_map[box] == label, trace)]
    if tolerance > 0:
        from .outline_simplification import simplify_polygons

        out = simplify_polygons(label_map, out, tolerance)
    return out
