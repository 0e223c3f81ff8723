"""Storey detection in front of §3.1, and the stray-cluster filter of the voxelization."""

from core_fixtures import box_surfaces, two_room_cloud
import numpy as np
import pytest

from room_segmentation.core import (
    SegmentationError,
    SegmentationParams,
    segment_rooms,
    segment_storeys,
    storeys,
    voxel_grid,
)

PERSISTENCE = SegmentationParams(clustering='persistence')
SLAB_TOP = 2.8      # upper storey's floor; the lower ceiling is at 2.5


def _detect(points, voxel_size=0.18):
    grid = voxel_grid.make_grid(points, voxel_size, 10**8)
    occupied = voxel_grid.occupancy(grid, voxel_grid.voxel_indices(grid, points))
    return storeys.find_storeys(points, occupied, float(grid.origin[2]), voxel_size,
                                min_height=1.8, min_share=0.2)


@pytest.fixture(scope='module')
def one_storey():
    points, room = two_room_cloud(seed=0, step=0.1)
    return points, room


@pytest.fixture(scope='module')
def two_storeys(one_storey):
    points, room = one_storey
    stacked = np.vstack([points, points + [0.0, 0.0, SLAB_TOP]])
    return stacked, len(points)


def _with_furniture(points, seed=0):
    """Add table tops at 0.75 m and shelves up to 2 m over most of the floor."""
    rng = np.random.default_rng(seed)
    tops = np.column_stack([rng.uniform(0.3, 7.7, 30000), rng.uniform(0.3, 2.7, 30000),
                            np.full(30000, 0.75)])
    shelf = np.column_stack([rng.uniform(0.5, 3.5, 8000), np.full(8000, 2.7),
                             rng.uniform(0.0, 2.0, 8000)])
    return np.vstack([points, tops, shelf])


def test_single_storey_is_one(one_storey):
    found = _detect(one_storey[0])
    assert found.count == 1 and len(found.splits) == 0
    assert abs(found.floors[0] - 0.0) < 0.2


def test_furniture_is_no_storey(one_storey):
    assert _detect(_with_furniture(one_storey[0])).count == 1


def test_low_rooms_beside_a_hall_are_no_storey(one_storey):
    # a 4.6 m high hall next to the 2.5 m rooms: the empty grid above their ceiling is no storey
    points = one_storey[0]
    rng = np.random.default_rng(3)
    n = 40000
    hall = np.column_stack([rng.uniform(8, 14, n), rng.uniform(0, 3, n), rng.uniform(0, 4.6, n)])
    side = rng.integers(0, 4, n)
    hall[side == 0, 2] = 0.0                   # floor
    hall[side == 1, 2] = 4.6                   # ceiling
    hall[side == 2, 1] = rng.choice([0.0, 3.0], int((side == 2).sum()))     # long walls
    hall[side == 3, 0] = 14.0                  # end wall
    assert _detect(np.vstack([points, hall])).count == 1


def test_two_storeys_split_inside_the_slab(two_storeys):
    points, n_lower = two_storeys
    found = _detect(points)
    assert found.count == 2
    assert 2.5 < found.splits[0] < SLAB_TOP
    assert abs(found.floors[1] - SLAB_TOP) < 0.2
    side = found.index_of(points[:, 2])
    np.testing.assert_array_equal(side, np.r_[np.zeros(n_lower), np.ones(len(points) - n_lower)])


@pytest.mark.parametrize('slab_top', [2.6, 2.75, 3.2])
def test_split_between_ceiling_and_floor_for_thin_and_thick_slabs(one_storey, slab_top):
    points = one_storey[0]
    found = _detect(np.vstack([points, points + [0.0, 0.0, slab_top]]))
    assert found.count == 2
    assert 2.52 < found.splits[0] < slab_top - 0.02


def test_three_storeys(one_storey):
    points = one_storey[0]
    stack = np.vstack([points + [0.0, 0.0, k * SLAB_TOP] for k in range(3)])
    found = _detect(stack)
    assert found.count == 3
    np.testing.assert_allclose(found.floors, [0.0, SLAB_TOP, 2 * SLAB_TOP], atol=0.2)


def test_multi_storey_cloud_is_refused_with_its_floors(two_storeys):
    with pytest.raises(SegmentationError) as info:
        segment_rooms(two_storeys[0], PERSISTENCE)
    message = str(info.value)
    assert '\n' not in message
    assert '2 storeys' in message and 'storey to 0..1' in message and '--storey' in message


@pytest.mark.parametrize('k', [0, 1])
def test_one_storey_of_two(one_storey, two_storeys, k):
    points, n_lower = two_storeys
    seg = segment_rooms(points, PERSISTENCE.replace(storey=k))
    mine = slice(0, n_lower) if k == 0 else slice(n_lower, None)
    other = slice(n_lower, None) if k == 0 else slice(0, n_lower)
    assert (seg.labels[other] == -1).all()
    # the chosen storey is segmented as if it were alone: two rooms split at the wall
    room = one_storey[1]
    labels = seg.labels[mine]
    assert seg.n_rooms == 2
    for side in (0, 1):
        ids, counts = np.unique(labels[(room == side) & (labels >= 0)], return_counts=True)
        assert counts.max() / counts.sum() > 0.95
        assert (labels[room == side] >= 0).mean() > 0.9


def test_every_storey_segmented_alone_with_ids_unique_across_storeys(two_storeys):
    points, n_lower = two_storeys
    building = segment_storeys(points, PERSISTENCE)
    assert len(building.storeys) == 2 and not building.errors
    np.testing.assert_allclose(building.levels.floors, [0.0, SLAB_TOP], atol=0.2)
    # storey k is what segment_rooms gives with storey = k, its ids after those below it
    alone = [segment_rooms(points, PERSISTENCE.replace(storey=k)) for k in (0, 1)]
    shift = alone[0].n_rooms
    np.testing.assert_array_equal(building.storeys[0].labels, alone[0].labels)
    np.testing.assert_array_equal(building.storeys[1].labels,
                                  np.where(alone[1].labels >= 0, alone[1].labels + shift, -1))
    labels = building.labels
    assert set(labels[:n_lower][labels[:n_lower] >= 0]) == {0, 1}
    assert set(labels[n_lower:][labels[n_lower:] >= 0]) == {2, 3}
    assert [r.room_id for r in building.rooms] == [0, 1, 2, 3]
    assert [building.storey_of_room(i) for i in range(5)] == [0, 0, 1, 1, None]
    # a query's height picks the storey: the same x, y is a room below and one above
    xy = building.storeys[0].grid.cell_centres_xy(np.argwhere(alone[0].room_map == 0)[:1])[0]
    answers = building.room_at([[xy[0], xy[1], 1.0], [xy[0], xy[1], SLAB_TOP + 1.0]])
    assert answers[0] == 0 and answers[1] == alone[1].room_at(xy[None])[0] + shift


def test_two_storeys_without_the_ground_floor_are_two(two_storeys, one_storey):
    # a mapping stack removed the ground: the lower storey's points within 0.1 m of its floor
    # are left out, so its free space stands on nothing (the floor is laid at the walls' feet
    # for finding the storeys, as the interior step lays it); each room keeps its own id
    points, n_lower = two_storeys
    ground = np.zeros(len(points), dtype=bool)
    ground[:n_lower] = points[:n_lower, 2] < 0.1
    cloud = points[~ground]
    building = segment_storeys(cloud, PERSISTENCE)
    assert len(building.storeys) == 2 and not building.errors
    np.testing.assert_allclose(building.levels.floors, [0.0, SLAB_TOP], atol=0.2)
    labels, lower = building.labels, np.arange(len(cloud)) < n_lower - ground.sum()
    room = np.concatenate([one_storey[1], one_storey[1]])[~ground]
    for mine, ids in ((lower, {0, 1}), (~lower, {2, 3})):
        assert set(labels[mine & (labels >= 0)]) == ids
        for side in (0, 1):                          # one room per room, on each storey
            got = labels[mine & (room == side) & (labels >= 0)]
            assert np.bincount(got).max() / len(got) > 0.95
    # with the ground, nothing is laid and the storeys are those found before
    assert segment_storeys(points, PERSISTENCE).levels.floors == pytest.approx(
        building.levels.floors, abs=0.2)


def test_a_single_storey_cloud_is_one_result(one_storey):
    building = segment_storeys(one_storey[0], PERSISTENCE)
    assert len(building.storeys) == 1 and building.levels is None
    np.testing.assert_array_equal(building.labels,
                                  segment_rooms(one_storey[0], PERSISTENCE).labels)


def test_a_storey_that_cannot_be_segmented_is_named(two_storeys):
    points, n_lower = two_storeys
    upper = points[n_lower:][::2]                    # half the points of the upper storey
    cloud = np.vstack([points[:n_lower], upper])
    building = segment_storeys(cloud, PERSISTENCE.replace(min_points=n_lower - 1))
    assert building.storeys[0] is not None and building.storeys[1] is None
    assert f'storey 1 has {len(upper)} points' in building.errors[1]
    assert (building.labels[n_lower:] == -1).all() and building.n_rooms == 2
    with pytest.raises(SegmentationError, match=r'no storey of the 2 could be segmented '
                                                r'\(storey 0: storey 0 has'):
        segment_storeys(cloud, PERSISTENCE.replace(min_points=n_lower + 1))


def test_storey_out_of_range(two_storeys, one_storey):
    with pytest.raises(SegmentationError, match=r'storey=2 was asked for, but the cloud holds 2'):
        segment_rooms(two_storeys[0], PERSISTENCE.replace(storey=2))
    with pytest.raises(SegmentationError, match=r'storey=1 was asked for, but the cloud holds 1'):
        segment_rooms(one_storey[0], PERSISTENCE.replace(storey=1))


def test_storey_zero_of_a_single_storey_is_the_whole_cloud(one_storey):
    points = one_storey[0]
    a = segment_rooms(points, PERSISTENCE)
    b = segment_rooms(points, PERSISTENCE.replace(storey=0))
    np.testing.assert_array_equal(a.labels, b.labels)


def _brute_force_body(points, gap, min_fraction):
    """Clusters of gap-cubes touching in the 26-neighbourhood, by flood fill over the cubes."""
    cube = np.floor((points - points.min(axis=0)) / gap).astype(int)
    cells = {tuple(c) for c in cube}
    comp, n = {}, 0
    for c in cells:
        if c in comp:
            continue
        stack = [c]
        comp[c] = n
        while stack:
            x, y, z = stack.pop()
            for d in np.ndindex(3, 3, 3):
                nb = (x + d[0] - 1, y + d[1] - 1, z + d[2] - 1)
                if nb in cells and nb not in comp:
                    comp[nb] = n
                    stack.append(nb)
        n += 1
    label = np.array([comp[tuple(c)] for c in cube])
    size = np.bincount(label)
    return (size >= min_fraction * len(points))[label] | (size == size.max())[label]


def test_main_body_against_brute_force():
    rng = np.random.default_rng(5)
    body = rng.uniform(0, 10, (5000, 3))
    near = rng.uniform(0, 1, (40, 3)) + [11.0, 0, 0]       # 1 m gap: joined at gap 2
    far = rng.uniform(0, 1, (30, 3)) + [20.0, 5, 5]        # a small far cluster: dropped
    big_far = rng.uniform(0, 2, (200, 3)) + [40.0, 40, 0]  # far but 3.8 % of the points: kept
    strays = rng.uniform(-500, 500, (10, 3))
    points = np.vstack([body, near, far, big_far, strays])
    for gap, frac in ((2.0, 0.01), (0.5, 0.01), (2.0, 0.1), (3.0, 0.0)):
        np.testing.assert_array_equal(voxel_grid.main_body(points, gap, frac),
                                      _brute_force_body(points, gap, frac))
    kept = voxel_grid.main_body(points, 2.0, 0.01)
    assert kept[:5040].all() and not kept[5040:5070].any() and kept[5070:5270].all()
    assert voxel_grid.main_body(points, 0.0, 0.01).all()


def test_main_body_keeps_a_cloud_sparse_all_over():
    # points 3 m apart: every cube is its own cluster, so there is no main body to protect
    grid = np.stack(np.meshgrid(*[np.arange(0, 30, 3.0)] * 3, indexing='ij'), -1).reshape(-1, 3)
    assert voxel_grid.main_body(grid, 2.0, 0.01).all()


def test_slab_split_between_ceiling_and_floor_bands():
    rng = np.random.default_rng(8)
    ceiling = rng.normal(2.50, 0.004, 5000)
    floor = rng.normal(2.80, 0.004, 5000)
    wall = rng.uniform(2.2, 3.2, 200)
    z = np.concatenate([ceiling, floor, wall])
    split = storeys._slab_split(z, 2.2, 2.9, 2.72)
    assert 2.52 < split < 2.78
    # a sloped ceiling (no dense band) under an empty slab, a floor with a sparse lower tail:
    # the split is in the empty slab, and no floor point falls to the storey below
    sloped = rng.uniform(3.9, 4.42, 3000)
    upper = np.concatenate([rng.normal(4.78, 0.008, 5000), rng.uniform(4.72, 4.76, 40)])
    split = storeys._slab_split(np.concatenate([sloped, upper]), 4.3, 4.85, 4.67)
    assert 4.42 < split < upper.min()
    # nothing in the upper floor's voxel: the split falls back to the voxel's bottom
    assert storeys._slab_split(ceiling, 2.2, 2.9, 2.72) == pytest.approx(2.72)


def test_a_storey_overhanging_the_one_below_is_found(one_storey):
    # the upper storey is moved 7 m along the 8 m building: 1 m of it stands on the lower one
    # (7 % of the footprint: too little to be found by its stacked runs alone), the rest has
    # nothing under its floor
    points = one_storey[0]
    upper = points + [7.0, 0.0, SLAB_TOP]
    found = _detect(np.vstack([points, upper]))
    assert found.count == 2
    np.testing.assert_allclose(found.floors, [0.0, SLAB_TOP], atol=0.2)
    assert (found.index_of(points[:, 2]) == 0).all()
    assert (found.index_of(upper[:, 2]) == 1).all()


def test_solid_blocks_in_a_tall_hall_are_no_storey():
    # a 6 m high hall, half its floor under two blocks of stacked goods 2.4 m high, scanned
    # from the outside only: nothing lies under their tops, and the hall's air beside them
    # reaches the tops from the side, so they are no overhanging storey
    rng = np.random.default_rng(4)
    hall = box_surfaces([0, 0, 0], [8, 6, 6], rng)
    blocks = [([0.5, 1.0, 0.0], [3.5, 5.0, 2.4]), ([4.5, 1.0, 0.0], [7.5, 5.0, 2.4])]
    under = np.zeros(len(hall), dtype=bool)
    for lo, hi in blocks:
        under |= ((hall[:, 2] < 0.05) & (hall[:, 0] > lo[0]) & (hall[:, 0] < hi[0])
                  & (hall[:, 1] > lo[1]) & (hall[:, 1] < hi[1]))
    tops = [box_surfaces(lo, hi, rng, faces=('ceiling', 'walls')) for lo, hi in blocks]
    assert _detect(np.vstack([hall[~under]] + tops)).count == 1
