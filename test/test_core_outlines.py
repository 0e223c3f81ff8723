"""Room outlines: the rings of a room map's cells against brute force and by hand."""

import numpy as np
import pytest
from scipy import ndimage

from room_segmentation.core.outlines import cell_polygons, cell_rings, label_polygons, ring_area
from room_segmentation.simulation.geometry import points_in_polygon


def _cells_inside(polygons, shape) -> np.ndarray:
    """Brute force: the cells whose centre lies inside the polygons (even-odd over rings)."""
    i, j = np.meshgrid(np.arange(shape[0]) + 0.5, np.arange(shape[1]) + 0.5, indexing='ij')
    centres = np.column_stack([i.ravel(), j.ravel()])
    inside = np.zeros(len(centres), dtype=bool)
    for rings in polygons:
        for ring in rings:
            inside ^= points_in_polygon(centres, ring)
    return inside.reshape(shape)


@pytest.mark.parametrize('seed', range(6))
def test_polygons_enclose_exactly_the_cells_against_brute_force(seed):
    rng = np.random.default_rng(seed)
    for _ in range(40):
        shape = tuple(int(v) for v in rng.integers(1, 30, 2))
        mask = rng.random(shape) < rng.uniform(0.1, 0.95)
        polygons = cell_polygons(mask)
        np.testing.assert_array_equal(_cells_inside(polygons, shape), mask)
        assert len(polygons) == ndimage.label(mask)[1]          # one per 4-connected region
        areas = [[ring_area(r) for r in rings] for rings in polygons]
        assert all(a[0] > 0 and all(h < 0 for h in a[1:]) for a in areas)   # RFC 7946 order
        assert sum(map(sum, areas)) == pytest.approx(mask.sum())
        assert [a[0] for a in areas] == sorted((a[0] for a in areas), reverse=True)
        for rings in polygons:                      # corners are turns, on the cell lattice
            for ring in rings:
                assert len(ring) >= 4 and len(ring) % 2 == 0
                assert np.array_equal(ring, np.round(ring))
                step = np.diff(np.vstack([ring, ring[:1]]), axis=0)
                assert ((step[:, 0] == 0) ^ (step[:, 1] == 0)).all()   # axis-parallel edges


def test_rings_by_hand():
    one = np.zeros((3, 3), dtype=bool)
    one[1, 1] = True
    (ring,) = cell_rings(one)
    assert ring.tolist() == [[1, 1], [2, 1], [2, 2], [1, 2]]
    # an L of three cells: six corners
    ell = np.zeros((3, 3), dtype=bool)
    ell[0, 0] = ell[1, 0] = ell[0, 1] = True
    (ring,) = cell_rings(ell)
    assert len(ring) == 6 and ring_area(ring) == 3.0
    # two cells touching at a corner are two regions (4-connected), either diagonal
    for a, b in (((0, 0), (1, 1)), ((1, 0), (0, 1))):
        pinch = np.zeros((2, 2), dtype=bool)
        pinch[a] = pinch[b] = True
        polygons = cell_polygons(pinch)
        assert [len(p) for p in polygons] == [1, 1]
        assert [ring_area(p[0]) for p in polygons] == [1.0, 1.0]
    # a ring of 8 cells around an empty one: one polygon with one hole
    frame = np.ones((3, 3), dtype=bool)
    frame[1, 1] = False
    (polygon,) = cell_polygons(frame)
    assert [ring_area(r) for r in polygon] == [9.0, -1.0]
    # an island inside the hole of a larger region: two polygons, the island not a hole
    nested = np.ones((5, 5), dtype=bool)
    nested[1:4, 1:4] = False
    nested[2, 2] = True
    polygons = cell_polygons(nested)
    assert [[ring_area(r) for r in p] for p in polygons] == [[25.0, -9.0], [1.0]]
    assert cell_polygons(np.zeros((4, 4), dtype=bool)) == []


def test_label_polygons_trace_each_label_in_its_box():
    # every label of a random label map, traced in its bounding box, gives the polygons of
    # its whole-map mask (corner units of the map); labels absent from the map are absent
    rng = np.random.default_rng(9)
    label_map = rng.integers(-1, 5, (23, 17))
    label_map[label_map == 3] = -1
    traced = label_polygons(label_map)
    assert sorted(traced) == [0, 1, 2, 4]
    for label, polygons in traced.items():
        whole = cell_polygons(label_map == label)
        assert len(polygons) == len(whole)
        for got, want in zip(polygons, whole):
            assert len(got) == len(want)
            for a, b in zip(got, want):
                np.testing.assert_array_equal(a, b)
    assert label_polygons(np.full((3, 3), -1)) == {}
