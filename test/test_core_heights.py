"""Room heights and volumes: by hand on a small grid, and against simulated buildings."""

import numpy as np
import pytest

from room_segmentation.core import segment_rooms
from room_segmentation.core.heights import TALL_ROOM_M, room_heights, tall_rooms_warning
from room_segmentation.simulation import Ceiling, Layout, Room, furnish, simulate


def test_room_heights_by_hand():
    # 4 x 1 stacks of 8 voxels (0.5 m): floor voxel 0, ceiling voxel 5 (busy after the
    # morphology), free space above the ceiling (layers 6-7, over a lower ceiling)
    s = 0.5
    busy = np.zeros((4, 1, 8), dtype=bool)
    busy[:, :, 0] = busy[:, :, 5] = True
    busy[2, 0, 5] = False                           # the ceiling over cell 2 was not seen
    busy[3, 0, 1] = True                            # cell 3: a table top, no ceiling
    busy[3, 0, 5] = False
    room_map = np.zeros((4, 1), dtype=np.int64)
    pts, vox = [], []

    def add(i, k, *heights):
        for z in heights:
            pts.append(z)
            vox.append(np.ravel_multi_index((i, 0, k), busy.shape))

    for i in range(4):
        add(i, 0, 0.10, 0.20)                       # floor points: mean 0.15
        add(i, 2, 1.3)                              # a point in mid-air does not count
    add(0, 5, 2.70, 2.80)                           # ceilings 2.75 and 2.85
    add(1, 5, 2.80, 2.90)
    add(3, 1, 0.80)                                 # the table top: under MIN_CEILING_M
    h = room_heights(np.array(pts), np.array(vox), busy, room_map, s)
    assert h.floor_z[0] == pytest.approx(0.15)
    assert h.height_m[0] == pytest.approx(np.median([2.60, 2.70]))
    # cells 2 and 3 take the median height
    assert h.volume_m3[0] == pytest.approx(s * s * (2.60 + 2.70 + 2.65 + 2.65))
    # a room with no floor seen has no height
    nothing = room_heights(np.array(pts), np.array(vox), np.zeros_like(busy), room_map, s)
    assert np.isnan(nothing.height_m[0]) and np.isnan(nothing.volume_m3[0])
    assert np.isnan(nothing.floor_z[0])
    # a floor without a ceiling seen (the highest run is 1.15 m over it, under MIN_CEILING_M):
    # its height is known, the clear height is not
    floor_only = np.zeros_like(busy)
    floor_only[:, :, 0] = floor_only[:, :, 2] = True
    no_ceiling = room_heights(np.array(pts), np.array(vox), floor_only, room_map, s)
    assert no_ceiling.floor_z[0] == pytest.approx(0.15) and np.isnan(no_ceiling.height_m[0])


@pytest.fixture(scope='module')
def three_rooms():
    """Three rooms in a row: flat at 2.4 m and 3.1 m, and sloped 12 deg (2.5 m at its centre)."""
    poly = [np.array([[x0, 0], [x0 + 5, 0], [x0 + 5, 4.5], [x0, 4.5]], float)
            for x0 in (0.0, 5.0, 10.0)]
    ceilings = [Ceiling(2.4), Ceiling(3.1), Ceiling(2.5, slope_deg=12.0, direction_deg=90.0)]
    layout = Layout([Room(p, c, f'r{k}') for k, (p, c) in enumerate(zip(poly, ceilings))],
                    outline=np.array([[0, 0], [15, 0], [15, 4.5], [0, 4.5]], float),
                    wall_thickness=0.2)
    layout.add_door(0, 1, along=0.5)
    layout.add_door(1, 2, along=0.5)
    furnish(layout, np.random.default_rng(4), 'normal')
    scan = simulate(layout, seed=4, n_points=250_000)
    return scan, segment_rooms(scan.points), ceilings


def test_heights_and_volumes_of_simulated_rooms(three_rooms):
    scan, seg, ceilings = three_rooms
    truth = {0: 2.4, 1: 3.1, 2: 2.5}               # at the room's centre = its mean
    found = {}
    for room in seg.rooms:
        mine = scan.gt_labels[seg.labels == room.room_id]
        found[int(np.bincount(mine[mine >= 0]).argmax())] = room
    assert sorted(found) == [0, 1, 2]
    for gt_room, room in found.items():
        # furniture stands on the floor of every room: it moves neither height nor volume
        assert room.height_m == pytest.approx(truth[gt_room], abs=0.06)
        assert room.volume_m3 / room.area_m2 == pytest.approx(truth[gt_room], rel=0.04)
    assert seg.warnings == []


def test_a_cloud_without_its_floor_gets_its_floors_and_heights(three_rooms):
    # the floor's points left out (a mapping stack removed the ground): the floor laid at the
    # walls' feet gives each room its floor and clear height, not those of its desk tops
    scan, seg, ceilings = three_rooms
    cut = scan.points[:, 2] > 0.1
    floorless = segment_rooms(scan.points[cut])
    truth = {0: 2.4, 1: 3.1, 2: 2.5}
    found = {}
    for room in floorless.rooms:
        mine = scan.gt_labels[cut][floorless.labels == room.room_id]
        found[int(np.bincount(mine[mine >= 0]).argmax())] = room
    assert sorted(found) == [0, 1, 2]
    for gt_room, room in found.items():
        assert 0.0 <= room.floor_z <= 0.1 + 0.18      # the wall's foot, within a voxel
        assert room.height_m == pytest.approx(truth[gt_room], abs=0.2)
    # cut to a band of 0.1-2.0 m (walls, no ceiling): no room has a height, though shelf and
    # cupboard tops stand over a few of its cells
    band = segment_rooms(scan.points[cut & (scan.points[:, 2] < 2.0)])
    assert band.n_rooms >= 2
    assert all(np.isnan(r.height_m) and np.isnan(r.volume_m3) for r in band.rooms)


def test_a_cloud_in_feet_gets_a_warning(three_rooms):
    scan, seg, _ = three_rooms
    assert tall_rooms_warning(np.array([r.height_m for r in seg.rooms]),
                              np.array([r.area_m2 for r in seg.rooms])) is None
    feet = segment_rooms(scan.points / 0.3048)
    assert any('convert them to metres (x 0.3048)' in w for w in feet.warnings)
    # a hall among rooms of an ordinary height does not warn, however much floor it holds
    # (a warehouse with its offices); a tall hall alone, or rooms all tall, do
    assert tall_rooms_warning(np.array([9.0, 2.5, 2.5]), np.array([10.0, 20.0, 20.0])) is None
    assert tall_rooms_warning(np.array([9.0, 3.0, 3.0, 3.0]),
                              np.array([400.0, 20.0, 20.0, 20.0])) is None
    line = tall_rooms_warning(np.array([9.0, np.nan]), np.array([60.0, 20.0]))
    assert line.startswith('the rooms are 9.0 m high') and TALL_ROOM_M < 9.0
    assert tall_rooms_warning(np.array([8.2, 8.5, 6.9, 9.0, 2.0]), np.ones(5)) is not None


def test_a_warehouse_hall_with_offices_reads_its_height_and_gets_no_feet_warning():
    # a 24 x 16 m hall under a 9 m roof holding 80 % of the floor, two 3 m offices and a
    # store along its south side, one door each
    hall = Room(np.array([[0, 5], [24, 5], [24, 21], [0, 21]], float), Ceiling(9.0), 'hall')
    side = [Room(np.array([[x0, 0], [x1, 0], [x1, 5], [x0, 5]], float), Ceiling(3.0), f's{k}')
            for k, (x0, x1) in enumerate(((0, 4), (4, 8), (8, 24)))]
    layout = Layout([hall] + side, outline=np.array([[0, 0], [24, 0], [24, 21], [0, 21]], float),
                    wall_thickness=0.25)
    for k in (1, 2, 3):
        layout.add_door(0, k, along=0.5)
    scan = simulate(layout, seed=1, n_points=300_000)
    seg = segment_rooms(scan.points)
    by_gt = {}
    for room in seg.rooms:
        mine = scan.gt_labels[seg.labels == room.room_id]
        if room.area_m2 >= 4.0 and (mine >= 0).any():
            by_gt.setdefault(int(np.bincount(mine[mine >= 0]).argmax()), []).append(room)
    assert sorted(by_gt) == [0, 1, 2, 3]
    (hall_found,) = by_gt[0]
    assert hall_found.area_m2 == pytest.approx(24 * 16, rel=0.08)
    assert hall_found.height_m == pytest.approx(9.0, abs=0.06)
    assert all(r.height_m == pytest.approx(3.0, abs=0.06) for k in (1, 2, 3) for r in by_gt[k])
    assert seg.warnings == []                        # not "in feet": the offices are 3 m


def test_a_large_cloud_reads_every_kth_point_for_the_heights(three_rooms, monkeypatch):
    # 3e7 points are read one in 15 (MAX_POINTS = 2 M); here 250 k points one in 4
    from room_segmentation.core import heights

    scan, seg, _ = three_rooms
    monkeypatch.setattr(heights, 'MAX_POINTS', 60_000)
    sparse = segment_rooms(scan.points)
    assert [r.room_id for r in sparse.rooms] == [r.room_id for r in seg.rooms]
    for a, b in zip(sparse.rooms, seg.rooms):
        assert a.height_m == pytest.approx(b.height_m, abs=0.03)
        assert a.volume_m3 == pytest.approx(b.volume_m3, rel=0.02)
