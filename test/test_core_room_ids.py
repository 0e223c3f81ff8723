"""Room ids carried from one segmentation of a growing map to the next (core.room_ids)."""

from core_fixtures import map_segmentation
import numpy as np
import pytest

from room_segmentation.core import BuildingSegmentation, segment_storeys
from room_segmentation.core.result import Room, VoxelGrid
from room_segmentation.core.room_ids import carry_room_ids, renumbered
from room_segmentation.core.storeys import Storeys
from room_segmentation.simulation import make_demo_building

GRID = VoxelGrid(np.array([0.0, 0.0, 0.0]), 0.5, (8, 4, 6))


def _building(room_map, grid=GRID):
    """A one-storey result holding only ``room_map`` (0.5 m cells) and its rooms."""
    room_map = np.asarray(room_map, dtype=np.int32)
    rooms = [Room(room_id=int(r), point_count=1, area_m2=0.25 * int((room_map == r).sum()),
                  centroid=np.zeros(3), bbox_min=np.zeros(3), bbox_max=np.ones(3))
             for r in np.unique(room_map[room_map >= 0])]
    return BuildingSegmentation([map_segmentation(grid, room_map, rooms)])


def _ids(building):
    return building.storeys[0].room_map


def test_a_split_a_merge_and_a_new_room_by_hand():
    # before: room 0 = columns 0-3, room 1 = columns 4-7 (8 x 4 cells)
    before = np.zeros((8, 4), dtype=np.int32)
    before[4:] = 1
    # now numbered afresh: room 0's columns 0-2 and 3 are two rooms (the larger keeps 0, the
    # other takes 2, the smallest id neither result has), room 1 is 5
    split = np.array([[7] * 4] * 3 + [[3] * 4] + [[5] * 4] * 4, dtype=np.int32)
    got = _ids(carry_room_ids(_building(before), _building(split)))
    np.testing.assert_array_equal(got[:3], 0)
    np.testing.assert_array_equal(got[3], 2)
    np.testing.assert_array_equal(got[4:], 1)
    # both merged into one room: the id of the one it overlaps most (0 here: 5 columns of 8)
    merged = np.full((8, 4), 9, dtype=np.int32)
    grown = before.copy()
    grown[:5] = 0
    grown[5:] = 1
    assert (_ids(carry_room_ids(_building(grown), _building(merged))) == 0).all()
    # a room overlapping less than half of the smaller one keeps no id: before, only room 0
    # (columns 0-3) was mapped; now a room of columns 3-6 (4 of its 16 cells in room 0)
    west = np.full((8, 4), -1, dtype=np.int32)
    west[:4] = 0
    shifted = np.full((8, 4), -1, dtype=np.int32)
    shifted[3:7] = 4
    out = carry_room_ids(_building(west), _building(shifted))
    assert set(_ids(out)[_ids(out) >= 0].tolist()) == {1}
    assert [r.room_id for r in out.rooms] == [1]
    # nothing to carry from
    assert carry_room_ids(None, _building(split)).rooms[0].room_id == 3
    with pytest.raises(ValueError, match=r'min_share must be a number in \(0, 1\], got 0'):
        carry_room_ids(_building(before), _building(split), min_share=0)


def test_a_storey_above_a_one_storey_result_gets_new_ids():
    before = _building(np.zeros((8, 4), dtype=np.int32))
    lower = map_segmentation(GRID, np.full((8, 4), 0, dtype=np.int32),
                             before.storeys[0].rooms)
    upper_grid = VoxelGrid(np.array([0.0, 0.0, 3.0]), 0.5, (8, 4, 6))
    upper = map_segmentation(upper_grid, np.full((8, 4), 1, dtype=np.int32),
                             [Room(room_id=1, point_count=1, area_m2=8.0, centroid=np.zeros(3),
                                   bbox_min=np.zeros(3), bbox_max=np.ones(3))])
    two = BuildingSegmentation([lower, upper], Storeys(np.array([0.0, 3.0]), np.array([2.9])))
    out = carry_room_ids(before, two)
    # the storey above lies over room 0, but the one-storey result says nothing up there
    assert [r.room_id for r in out.rooms] == [0, 1]
    assert (out.storeys[1].room_map == 1).all()


@pytest.fixture(scope='module')
def demo():
    points, gt = make_demo_building(seed=0, n_points=120_000)
    return points, gt, segment_storeys(points)


def _room_of_gt(labels, gt):
    """Ground-truth room -> the id most of its points got."""
    out = {}
    for g in np.unique(gt[gt >= 0]):
        mine = labels[(gt == g) & (labels >= 0)]
        if len(mine):
            out[int(g)] = int(np.bincount(mine).argmax())
    return out


def test_a_shuffled_numbering_is_undone(demo):
    points, gt, seg = demo
    ids = {r.room_id: k for k, r in zip(np.random.default_rng(3).permutation(seg.n_rooms) + 10,
                                        seg.rooms)}
    shuffled = BuildingSegmentation([renumbered(seg.storeys[0], ids)])
    assert not np.array_equal(shuffled.labels, seg.labels)
    back = carry_room_ids(seg, shuffled)
    np.testing.assert_array_equal(back.labels, seg.labels)
    np.testing.assert_array_equal(back.storeys[0].room_map, seg.storeys[0].room_map)
    assert [r.room_id for r in back.rooms] == [r.room_id for r in seg.rooms]


def test_a_growing_map_keeps_the_ids_of_its_rooms(demo):
    # first only the west part of the building was mapped, then all of it
    points, gt, whole = demo
    part = points[:, 0] < 7.5
    first = segment_storeys(points[part])
    carried = carry_room_ids(first, whole)
    before, after = _room_of_gt(first.labels, gt[part]), _room_of_gt(carried.labels, gt)
    # the ground-truth rooms wholly inside the first map keep their ids
    inside = [g for g in before
              if (points[gt == g, 0] < 7.5).mean() > 0.99 and list(before.values()).count(
                  before[g]) == 1]
    assert len(inside) >= 2
    assert all(after[g] == before[g] for g in inside)
    # every room is found as in the fresh numbering, only the ids change
    fresh = _room_of_gt(whole.labels, gt)
    assert len(set(after.values())) == len(set(fresh.values()))
    assert sorted(r.room_id for r in carried.rooms) == sorted(set(carried.labels[
        carried.labels >= 0].tolist()))


def test_ids_from_an_earlier_scan_as_labelled_points(demo):
    # an earlier run's labelled points (what segment --output keeps), its ids shuffled; the
    # same rooms found again take those ids
    from room_segmentation.core.room_ids import LabelledCloud

    points, gt, seg = demo
    shuffle = np.random.default_rng(1).permutation(seg.n_rooms) + 20
    earlier = np.where(seg.labels >= 0, shuffle[np.maximum(seg.labels, 0)], -1)
    carried = carry_room_ids(LabelledCloud(points, earlier), seg)
    np.testing.assert_array_equal(carried.labels, earlier)
    assert sorted(r.room_id for r in carried.rooms) == sorted(shuffle.tolist())
    # a labelled cloud of another storey's heights says nothing here
    high = LabelledCloud(points + [0.0, 0.0, 10.0], earlier)
    assert [r.room_id for r in carry_room_ids(high, seg).rooms] == list(range(seg.n_rooms))
    with pytest.raises(ValueError, match='needs \\(N, 3\\) points and N labels'):
        LabelledCloud(points, earlier[:-1])
