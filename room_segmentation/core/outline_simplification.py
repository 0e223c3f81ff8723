"""Simplified room outlines in which neighbouring rooms keep sharing their edges.

Not a stage of the paper. The exact outlines of :mod:`.outlines` follow the cell edges of the
room map, so an oblique wall comes out as a staircase of cell steps. Simplifying each room's
rings on their own (Douglas-Peucker) would move the two sides of a shared wall apart: gaps
and overlaps between neighbours. Here the room map is treated as a planar partition, as
topology-preserving simplifiers of map data do:

1. *nodes*: the cell corners where three or more labels meet (no room, -1, counts as a label)
   or where two labels meet across a corner (a pinch);
2. *chains*: the boundary between two nodes (or a closed boundary without a node) is one chain,
   whichever of its two sides traces it;
3. each chain is simplified once (Douglas-Peucker, within ``tolerance`` of its corners, its end
   nodes fixed), and every ring is rebuilt from its chains, so a shared wall is the same edges
   for both rooms;
4. a chain whose simplification touches or crosses another chain, or itself, or turns a ring
   around, or puts a hole outside its outer ring, is kept exact (its cell corners), and the
   test is repeated until nothing is left to revert.

The kept corners are cell corners, so every test is exact in integer arithmetic.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .outlines import Ring, ring_area, turns


@dataclass
class _Chain:
    """A stretch of boundary between two nodes, in its canonical direction.

    Attributes
    ----------
    corners : (K, 2) int64
        Every cell corner it passes, both ends included (equal for a closed chain).
    kept : (K,) bool
        The corners its simplification keeps (the ends always).
    at_nodes : bool
        Whether its ends are nodes (False for a closed boundary without one).
    """

    corners: np.ndarray
    at_nodes: bool
    kept: np.ndarray = field(default=None)

    def exact(self) -> np.ndarray:
        """The corners where the chain turns, and its ends: the exact boundary."""
        c = self.corners
        turns = np.zeros(len(c), dtype=bool)
        turns[[0, -1]] = True
        if len(c) > 2:
            before, after = c[1:-1] - c[:-2], c[2:] - c[1:-1]
            turns[1:-1] = before[:, 0] * after[:, 1] - before[:, 1] * after[:, 0] != 0
        if np.array_equal(c[0], c[-1]) and turns.sum() < 4:   # a closed chain keeps a ring
            turns[:] = True
        return turns


def simplify_polygons(label_map: np.ndarray, polygons: dict[int, list[list[Ring]]],
                      tolerance: float) -> dict[int, list[list[Ring]]]:
    """Simplify the traced polygons of every label, each shared boundary once.

    Parameters
    ----------
    label_map : (nx, ny) int ndarray
        The label per cell the polygons were traced from, -1 for none.
    polygons : dict of int -> list of list of (K, 2) float64 ndarray
        ``label_polygons`` traced with every corner (unit steps), in corner units.
    tolerance : float [cells]
        Largest distance of a dropped corner from the simplified edge that replaces it.

    Returns
    -------
    dict of int -> list of list of (K, 2) float64 ndarray
        The same structure: outer rings counter-clockwise, holes clockwise, corners on the
        cell lattice, no two rings crossing.
    """
    nodes = _node_corners(np.asarray(label_map))
    chains: dict[tuple, _Chain] = {}
    pieces = {label: [[_split_ring(ring.astype(np.int64), nodes, chains) for ring in rings]
                      for rings in polys] for label, polys in polygons.items()}
    for chain in chains.values():
        chain.kept = _douglas_peucker(chain.corners, tolerance)
    while True:
        bad = _crossing_chains(chains)
        out = {label: [[_assemble(ring, chains) for ring in rings] for rings in polys]
               for label, polys in pieces.items()}
        for label, polys in out.items():
            for rings, ring_pieces in zip(polys, pieces[label]):
                bad |= _broken_rings(rings, ring_pieces)
        bad = {key for key in bad if not np.array_equal(chains[key].kept,
                                                        chains[key].exact())}
        if not bad:
            return out
        for key in bad:
            chains[key].kept = chains[key].exact()


def _node_corners(label_map: np.ndarray) -> np.ndarray:
    """(nx + 1, ny + 1) bool: corners where >= 3 labels meet, or two labels across a corner.

    The four cells around corner (x, y) are (x - 1, y - 1), (x, y - 1), (x - 1, y) and (x, y);
    cells off the map count as label -1.
    """
    p = np.pad(label_map, 1, constant_values=-1)
    a, b, c, d = p[:-1, :-1], p[1:, :-1], p[:-1, 1:], p[1:, 1:]
    distinct = 1 + (b != a) + ((c != a) & (c != b)) + ((d != a) & (d != b) & (d != c))
    pinch = (a == d) & (b == c) & (a != b)
    return (distinct >= 3) | pinch


def _split_ring(ring: np.ndarray, nodes: np.ndarray,
                chains: dict[tuple, _Chain]) -> list[tuple[tuple, bool]]:
    """Cut a traced ring at its nodes into chains; register them; return (key, reversed)."""
    at_node = nodes[ring[:, 0], ring[:, 1]]
    if not at_node.any():                           # a closed boundary: start at its least corner
        start = int(np.lexsort((ring[:, 1], ring[:, 0]))[0])
        ring = np.roll(ring, -start, axis=0)
        cuts = [0, len(ring)]
    else:
        start = int(np.flatnonzero(at_node)[0])
        ring = np.roll(ring, -start, axis=0)
        cuts = list(np.flatnonzero(nodes[ring[:, 0], ring[:, 1]])) + [len(ring)]
    closed = np.vstack([ring, ring[:1]])
    out = []
    for lo, hi in zip(cuts[:-1], cuts[1:]):
        corners = closed[lo:hi + 1]
        if tuple(corners[0]) != tuple(corners[-1]):
            flip = tuple(corners[0]) > tuple(corners[-1])
        else:
            flip = tuple(corners[1]) > tuple(corners[-2])
        canonical = corners[::-1] if flip else corners
        key = (tuple(canonical[0]), tuple(canonical[1]))
        chains.setdefault(key, _Chain(np.ascontiguousarray(canonical), bool(at_node.any())))
        out.append((key, bool(flip)))
    return out


def _douglas_peucker(corners: np.ndarray, tolerance: float) -> np.ndarray:
    """Corners kept by Douglas-Peucker on a chain, ends fixed; a closed chain keeps three.

    A closed chain (first corner = last) is cut at its corner farthest from the first, and
    the two halves are simplified on their own.
    """
    pts = corners.astype(np.float64)
    kept = np.zeros(len(pts), dtype=bool)
    kept[[0, -1]] = True
    stack = [(0, len(pts) - 1)]
    if np.array_equal(corners[0], corners[-1]):
        far = int(np.argmax(np.hypot(*(pts - pts[0]).T)))
        kept[far] = True
        stack = [(0, far), (far, len(pts) - 1)]
    while stack:
        lo, hi = stack.pop()
        if hi - lo < 2:
            continue
        dist = _distance_to_segment(pts[lo + 1:hi], pts[lo], pts[hi])
        k = int(np.argmax(dist))
        if dist[k] > tolerance:
            kept[lo + 1 + k] = True
            stack += [(lo, lo + 1 + k), (lo + 1 + k, hi)]
    if np.array_equal(corners[0], corners[-1]) and kept.sum() < 4:
        far = np.flatnonzero(kept)[1]
        dist = _distance_to_segment(pts, pts[0], pts[far])
        kept[int(np.argmax(dist))] = True
    return kept


def _distance_to_segment(pts: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of each of ``pts`` (M, 2) to the segment from ``a`` to ``b``."""
    ab = b - a
    length2 = float(ab @ ab)
    t = np.zeros(len(pts)) if length2 == 0 else np.clip((pts - a) @ ab / length2, 0.0, 1.0)
    return np.hypot(*(pts - a - t[:, None] * ab).T)


def _assemble(ring_pieces: list[tuple[tuple, bool]], chains: dict[tuple, _Chain]) -> Ring:
    """A ring from the kept corners of its chains.

    Corners where the ring runs straight on are dropped, except nodes: a node where a third
    room's wall meets a straight wall stays a corner of both rooms, so neighbours share
    their corners as well as their edges.
    """
    parts, nodes = [], []
    for key, flip in ring_pieces:
        chain = chains[key]
        kept = chain.corners[chain.kept]
        parts.append((kept[::-1] if flip else kept)[:-1])
        at_node = np.zeros(len(parts[-1]), dtype=bool)
        at_node[0] = chain.at_nodes
        nodes.append(at_node)
    ring, at_node = np.concatenate(parts).astype(np.float64), np.concatenate(nodes)
    return ring[turns(ring) | at_node]


def _broken_rings(rings: list[Ring], ring_pieces: list[list[tuple[tuple, bool]]]) -> set:
    """Chains of a polygon whose rings came out degenerate, turned, or a hole outside."""
    bad: set = set()
    outer = rings[0]
    for k, ring in enumerate(rings):
        area = ring_area(ring) if len(ring) >= 3 else 0.0
        wrong = area <= 0 if k == 0 else area >= 0
        if k > 0 and not wrong and len(outer) >= 3:
            wrong = not _inside(0.5 * (ring[0] + ring[1]), outer)
        if wrong:
            bad |= {key for key, _ in ring_pieces[k]} | {key for key, _ in ring_pieces[0]}
    return bad


def _inside(point: np.ndarray, ring: Ring) -> bool:
    """Even-odd test of one point against a ring (the point is not on the ring)."""
    x, y = float(point[0]), float(point[1])
    a, b = ring, np.roll(ring, -1, axis=0)
    spans = (a[:, 1] > y) != (b[:, 1] > y)
    with np.errstate(divide='ignore', invalid='ignore'):
        cross_x = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return bool(np.count_nonzero(spans & (cross_x > x)) % 2)


def _crossing_chains(chains: dict[tuple, _Chain]) -> set:
    """Keys of chains whose simplified edges touch or cross another edge of any chain.

    Two edges may meet only at one shared end, and not along a common line beyond it. The
    edges are swept in order of their least x, each tested against those whose x range
    overlaps its own.
    """
    keys = list(chains)
    starts, ends, owner = [], [], []
    for n, key in enumerate(keys):
        chain = chains[key]
        pts = chain.corners[chain.kept]
        starts.append(pts[:-1])
        ends.append(pts[1:])
        owner.append(np.full(len(pts) - 1, n))
    p, q, owner = np.concatenate(starts), np.concatenate(ends), np.concatenate(owner)
    lo, hi = np.minimum(p, q), np.maximum(p, q)
    order = np.argsort(lo[:, 0], kind='stable')
    p, q, owner, lo, hi = p[order], q[order], owner[order], lo[order], hi[order]
    reach = np.searchsorted(lo[:, 0], hi[:, 0], side='right')
    bad = set()
    for i in range(len(p)):
        j = np.arange(i + 1, reach[i])
        j = j[(lo[j, 1] <= hi[i, 1]) & (hi[j, 1] >= lo[i, 1])]
        if len(j) == 0:
            continue
        hit = _edges_conflict(p[i], q[i], p[j], q[j])
        if hit.any():
            bad.add(keys[owner[i]])
            bad.update(keys[n] for n in owner[j[hit]])
    return bad


def _edges_conflict(p1: np.ndarray, p2: np.ndarray, q1: np.ndarray,
                    q2: np.ndarray) -> np.ndarray:
    """(M,) bool: edge p1-p2 against edges q1-q2 (M, 2) whose boxes overlap it (int corners).

    True where they meet anywhere but at one shared end, or overlap along a line from it.
    """
    def orient(a, b, c):
        return np.sign((b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1])
                       - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0]))

    o1, o2 = orient(p1, p2, q1), orient(p1, p2, q2)
    o3, o4 = orient(q1, q2, p1), orient(q1, q2, p2)
    meet = (o1 * o2 <= 0) & (o3 * o4 <= 0)          # boxes overlap, so collinear ones meet
    same = [np.all(a == b, axis=-1) for a, b in ((p1, q1), (p1, q2), (p2, q1), (p2, q2))]
    shared = sum(s.astype(int) for s in same)
    collinear = (o1 == 0) & (o2 == 0)
    # with one shared end, the two other ends point the same way along a common line
    pivot = np.where((same[0] | same[1])[:, None], p1, p2)
    p_other = np.where((same[0] | same[1])[:, None], p2, p1)
    q_other = np.where((same[0] | same[2])[:, None], q2, q1)
    along = np.sum((p_other - pivot) * (q_other - pivot), axis=-1) > 0
    allowed = (shared == 1) & ~(collinear & along)
    return meet & ~allowed
