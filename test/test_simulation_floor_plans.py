"""Corridor-free floor plans: the partition tiles the footprint, doors reach every room."""

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from room_segmentation.evaluation.suites import (
    FLOOR_PLAN_BUILDINGS,
    FLOOR_PLAN_SUITES,
    build_suite,
)
from room_segmentation.simulation import simulate
from room_segmentation.simulation.floor_plans import floor_plan_building
from room_segmentation.simulation.geometry import (
    distance_to_boundary,
    points_in_polygon,
    signed_area,
)


def _wall_angles(layout) -> np.ndarray:
    """Direction [deg, mod 180] of every room edge."""
    out = []
    for room in layout.rooms:
        d = np.roll(room.polygon, -1, axis=0) - room.polygon
        out.append(np.rad2deg(np.arctan2(d[:, 1], d[:, 0])) % 180.0)
    return np.concatenate(out)


def _rooms_of_door(layout, door) -> list[int]:
    """The rooms whose outline passes through the door's centre (within 1 cm)."""
    return [i for i, r in enumerate(layout.rooms)
            if distance_to_boundary(door.centre[None], r.polygon)[0] < 0.01]


@pytest.mark.parametrize('slant', [0.0, 30.0])
def test_partition_tiles_the_footprint_with_convex_rooms(slant):
    layout = floor_plan_building(seed=7, slant_deg=slant, min_side=2.2)
    areas = np.array([abs(signed_area(r.polygon)) for r in layout.rooms])
    assert len(layout.rooms) >= 6
    assert areas.sum() == pytest.approx(abs(signed_area(layout.outline)), rel=1e-9)
    # no two rooms overlap: a grid of points lies in at most one room each
    lo, hi = layout.outline.min(axis=0), layout.outline.max(axis=0)
    g = np.stack(np.meshgrid(np.linspace(lo[0], hi[0], 157)[1:-1],
                             np.linspace(lo[1], hi[1], 113)[1:-1]), -1).reshape(-1, 2)
    inside = np.array([points_in_polygon(g, r.polygon) for r in layout.rooms])
    assert inside.sum(axis=0).max() == 1
    for r in layout.rooms:                       # convex and at least min_side wide
        p = r.polygon
        e = np.roll(p, -1, axis=0) - p
        turn = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
        assert (turn > -1e-9).all()
        normals = np.column_stack([-e[:, 1], e[:, 0]]) / np.linalg.norm(e, axis=1)[:, None]
        proj = p @ normals.T
        assert (proj.max(axis=0) - proj.min(axis=0)).min() >= 2.2 - 1e-9
    angles = _wall_angles(layout)
    off_axis = np.minimum(angles % 90.0, 90.0 - angles % 90.0)
    if slant == 0:
        assert off_axis.max() < 1e-6
    else:
        assert off_axis.max() > 5.0 and off_axis.max() <= 30.0 + 1e-6


def test_doors_join_every_room_and_some_rooms_have_several():
    layout = floor_plan_building(seed=3, extra_doors=0.6, double_doors=0.5)
    doors = [o for o in layout.openings if o.kind == 'door']
    pairs = [_rooms_of_door(layout, d) for d in doors]
    assert all(len(p) == 2 for p in pairs)         # every door is in a wall between two rooms
    n = len(layout.rooms)
    a, b = np.array(pairs).T
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n))
    assert connected_components(graph, directed=False)[0] == 1
    assert len(doors) > n - 1                      # more doors than a tree needs
    assert {round(d.width, 2) for d in doors} == {0.9, 1.5}
    assert any(o.kind == 'window' for o in layout.openings)
    assert not any(r.name == 'corridor' for r in layout.rooms)


def test_same_seed_same_plan_and_scan_ground_truth_per_room():
    a, b = floor_plan_building(seed=11), floor_plan_building(seed=11)
    assert len(a.rooms) == len(b.rooms)
    assert all(np.array_equal(p.polygon, q.polygon) for p, q in zip(a.rooms, b.rooms))
    assert any(len(p.polygon) != len(q.polygon) or not np.allclose(p.polygon, q.polygon)
               for p, q in zip(a.rooms, floor_plan_building(seed=12).rooms))
    scan = simulate(a, seed=1, n_points=150_000)
    raster, _ = scan.gt_raster(0.05)
    assert set(np.unique(raster[raster >= 0])) == set(range(len(a.rooms)))


def test_bad_arguments_are_clear_errors():
    with pytest.raises(ValueError, match='clutter'):
        floor_plan_building(clutter='messy')
    with pytest.raises(ValueError, match='slant_deg'):
        floor_plan_building(slant_deg=50.0)


def test_the_unseen_suite_draws_other_plans_of_the_same_kinds():
    seen, unseen = build_suite('floor_plans'), build_suite('floor_plans_unseen')
    assert len(seen) == len(unseen) == len(FLOOR_PLAN_BUILDINGS)
    assert [c.tags for c in seen] == [c.tags for c in unseen]
    assert unseen[0].name == 'unseen_plan_00' and unseen[0].suite == 'floor_plans_unseen'
    a = floor_plan_building(seed=FLOOR_PLAN_SUITES['floor_plans'][0], **FLOOR_PLAN_BUILDINGS[0])
    b = floor_plan_building(seed=FLOOR_PLAN_SUITES['floor_plans_unseen'][0],
                            **FLOOR_PLAN_BUILDINGS[0])
    assert len(a.rooms) != len(b.rooms) or not all(
        np.allclose(p.polygon, q.polygon) for p, q in zip(a.rooms, b.rooms)
        if p.polygon.shape == q.polygon.shape)
