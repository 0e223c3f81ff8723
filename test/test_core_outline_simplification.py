"""Simplified room outlines: still a partition of the plan, checked by brute force."""

import itertools

import numpy as np
import pytest

from room_segmentation.core.outlines import label_polygons, ring_area
from room_segmentation.simulation.geometry import points_in_polygon


def _rooms(rng, shape, n_rooms, holes=False) -> np.ndarray:
    """A room map of ``n_rooms`` Voronoi cells: boundaries at every angle, meeting in nodes."""
    seeds = rng.uniform(0, shape, (n_rooms, 2))
    i, j = np.meshgrid(np.arange(shape[0]) + 0.5, np.arange(shape[1]) + 0.5, indexing='ij')
    d = np.hypot(i[..., None] - seeds[:, 0], j[..., None] - seeds[:, 1])
    rooms = np.argmin(d, axis=-1).astype(np.int64)
    if holes:                                      # walls and pillars: no room
        rooms[rng.random(shape) < 0.04] = -1
        rooms[np.abs(np.sort(d, axis=-1)[..., 1] - d.min(axis=-1)) < 0.7] = -1
    return rooms


def _canonical(ring: np.ndarray) -> list:
    """A ring's corners from its least one, the corners where it runs straight on dropped."""
    before = ring - np.roll(ring, 1, axis=0)
    after = np.roll(ring, -1, axis=0) - ring
    ring = ring[before[:, 0] * after[:, 1] - before[:, 1] * after[:, 0] != 0]
    corners = [tuple(p) for p in ring.tolist()]
    k = corners.index(min(corners))
    return corners[k:] + corners[:k]


def _edges(polygons: dict) -> np.ndarray:
    """(E, 2, 2) every edge of every ring, each shared edge once (undirected)."""
    seen = set()
    for pieces in polygons.values():
        for rings in pieces:
            for ring in rings:
                for a, b in zip(ring.tolist(), np.roll(ring, -1, axis=0).tolist()):
                    seen.add(tuple(sorted((tuple(a), tuple(b)))))
    return np.array(sorted(seen), dtype=np.int64)


def _meet_elsewhere(e: np.ndarray, f: np.ndarray) -> bool:
    """Brute force: do two lattice segments share a point other than one common end?"""
    (a, b), (c, d) = e, f
    def cross(o, p, q):
        return int((p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0]))

    ends = {tuple(a), tuple(b)} & {tuple(c), tuple(d)}
    d1, d2, d3, d4 = cross(a, b, c), cross(a, b, d), cross(c, d, a), cross(c, d, b)
    if d1 == d2 == 0:                              # on one line: overlap beyond a shared end?
        axis = 0 if a[0] != b[0] else 1
        lo1, hi1 = sorted((a[axis], b[axis]))
        lo2, hi2 = sorted((c[axis], d[axis]))
        overlap = min(hi1, hi2) - max(lo1, lo2)
        return overlap > 0 or (overlap == 0 and not ends)
    if (d1 > 0) == (d2 > 0) and d1 != 0 and d2 != 0:
        return False
    if (d3 > 0) == (d4 > 0) and d3 != 0 and d4 != 0:
        return False
    return not ends                                # they meet: allowed only at a shared end


def test_a_tiny_tolerance_gives_the_exact_outlines():
    # the same rings, except that the simplified ones keep the nodes they run straight through
    rng = np.random.default_rng(3)
    for _ in range(150):
        label_map = rng.integers(-1, 4, tuple(int(v) for v in rng.integers(1, 15, 2)))
        exact, tiny = label_polygons(label_map), label_polygons(label_map, 1e-9)
        assert exact.keys() == tiny.keys()
        for label in exact:
            assert ([[_canonical(r) for r in p] for p in exact[label]]
                    == [[_canonical(r) for r in p] for p in tiny[label]])


@pytest.mark.parametrize('seed,holes', [(0, False), (1, False), (2, True), (3, True)])
def test_simplified_outlines_are_still_a_partition_against_brute_force(seed, holes):
    rng = np.random.default_rng(seed)
    shape = (48, 36)
    label_map = _rooms(rng, shape, 7, holes)
    exact = label_polygons(label_map)
    probes = rng.uniform(0, np.subtract(shape, 0.01), (4000, 2)) + 1e-4 * np.pi  # no lattice
    for tolerance in (0.5, 1.0, 2.0, 3.0):
        simple = label_polygons(label_map, tolerance)
        assert simple.keys() == exact.keys()
        n_simple = sum(len(r) for p in simple.values() for rings in p for r in rings)
        n_exact = sum(len(r) for p in exact.values() for rings in p for r in rings)
        assert n_simple < n_exact or tolerance < 1              # 0.5 keeps the nodes
        inside = {}
        for label, pieces in simple.items():
            assert len(pieces) == len(exact[label])             # no piece lost or added
            hit = np.zeros(len(probes), dtype=bool)
            for rings in pieces:
                areas = [ring_area(r) for r in rings]
                assert areas[0] > 0 and all(a < 0 for a in areas[1:])   # RFC 7946 order
                for ring in rings:
                    assert len(ring) >= 3 and np.array_equal(ring, np.round(ring))
                    hit ^= points_in_polygon(probes, ring)
            inside[label] = hit
            # every exact corner of the label lies within the tolerance of its new boundary
            new = np.concatenate([np.stack([r, np.roll(r, -1, axis=0)], axis=1)
                                  for rings in pieces for r in rings])
            old = np.concatenate([r for rings in exact[label] for r in rings])
            ab = new[:, 1] - new[:, 0]
            t = np.clip(np.einsum('mkd,kd->mk', old[:, None] - new[:, 0], ab)
                        / np.maximum((ab ** 2).sum(1), 1e-12), 0, 1)
            gap = np.hypot(*(old[:, None] - new[:, 0] - t[..., None] * ab).transpose(2, 0, 1))
            assert gap.min(axis=1).max() <= tolerance + 1e-9
        cover = np.sum(list(inside.values()), axis=0)
        assert cover.max() <= 1                                   # no two rooms overlap
        if not holes:                                             # and no gap between them
            assert cover.min() == 1
            total = sum(ring_area(r) for p in simple.values() for rings in p for r in rings)
            assert total == pytest.approx(shape[0] * shape[1])
        edges = _edges(simple)
        for e, f in itertools.combinations(edges, 2):               # no edges cross or touch
            assert not _meet_elsewhere(e, f), (tolerance, e.tolist(), f.tolist())


def test_an_oblique_wall_is_one_edge_shared_by_both_rooms():
    # two rooms either side of a wall at 30 deg: exact, a staircase of cell steps; simplified
    # within one cell, a single edge, the same for both rooms
    i, j = np.meshgrid(np.arange(40) + 0.5, np.arange(30) + 0.5, indexing='ij')
    label_map = np.where(j < np.tan(np.radians(30)) * i + 3, 0, 1)
    exact = label_polygons(label_map)
    simple = label_polygons(label_map, 1.0)
    assert len(exact[0][0][0]) > 30
    (below,), (above,) = simple[0][0], simple[1][0]
    assert len(below) == 4 and len(above) == 4                   # two quadrilaterals
    shared = {tuple(p) for p in below.tolist()} & {tuple(p) for p in above.tolist()}
    assert len(shared) == 2
    (x0, y0), (x1, y1) = sorted(shared)
    assert np.degrees(np.arctan2(y1 - y0, x1 - x0)) == pytest.approx(30, abs=1.5)
    assert ring_area(below) + ring_area(above) == pytest.approx(40 * 30)


def test_a_stretch_whose_simplification_would_cross_or_sweep_a_room_stays_exact():
    # room 1 reaches into room 0 with a bump 4 cells high, and room 2 is an island inside
    # the bump. Within 3 cells the bump's chord would cut the island; within 5 cells the
    # wall would pass under it and leave it in room 0. Either way the wall keeps its corners.
    label_map = np.zeros((30, 20), dtype=np.int64)
    label_map[:, :10] = 1
    label_map[10:20, 10:14] = 1
    label_map[13:17, 11:13] = 2
    probes = np.random.default_rng(0).uniform(0, np.subtract(label_map.shape, 0.01),
                                              (3000, 2)) + 1e-4 * np.pi
    for tolerance in (3.0, 5.0):
        simple = label_polygons(label_map, tolerance)
        outer, hole = simple[1][0]
        assert sorted(map(tuple, outer.tolist())) == sorted(
            [(0, 0), (30, 0), (30, 10), (20, 10), (20, 14), (10, 14), (10, 10), (0, 10)])
        assert ring_area(hole) < 0
        for e, f in itertools.combinations(_edges(simple), 2):
            assert not _meet_elsewhere(e, f)
        cover = np.zeros(len(probes), dtype=int)
        for pieces in simple.values():
            hit = np.zeros(len(probes), dtype=bool)
            for rings in pieces:
                for ring in rings:
                    hit ^= points_in_polygon(probes, ring)
            cover += hit
        assert (cover == 1).all()
