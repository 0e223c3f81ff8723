"""The building simulator: ground truth on a two-room building, non-Manhattan buildings, seeds."""

import numpy as np
import pytest

from room_segmentation.simulation import (
    Ceiling,
    Furniture,
    Layout,
    Room,
    ScannerModel,
    make_demo_building,
    office_building,
    simulate,
    two_room_layout,
)
from room_segmentation.simulation.geometry import (
    offset_polygon,
    points_in_polygon,
    signed_area,
    triangulate_polygon,
)


def test_two_room_ground_truth_follows_the_wall_between_them():
    layout = two_room_layout(width=8.0, depth=5.0, split=0.5, wall_thickness=0.2)
    scan = simulate(layout, seed=1, n_points=150_000)
    p, gt = scan.points, scan.gt_labels
    assert set(np.unique(gt)) <= {-1, 0, 1}
    assert np.sum(gt == 0) > 20_000 and np.sum(gt == 1) > 20_000
    # the dividing wall is 0.2 m thick around x = 4: room 0 ends at 3.9, room 1 starts at 4.1
    inside = gt >= 0
    assert p[gt == 0, 0].max() < 3.9 + 0.05
    assert p[gt == 1, 0].min() > 4.1 - 0.05
    # every labelled point off the walls lies in its own room's footprint
    fp = scan.footprints
    for room in (0, 1):
        xy = p[gt == room, :2]
        assert points_in_polygon(xy, offset_polygon(fp[room], -0.05)).mean() > 0.999
    # points in no room: door jambs and the ground seen through the windows
    assert np.mean(~inside) < 0.05
    outside = p[~inside]
    in_any = points_in_polygon(outside[:, :2], fp[0]) | points_in_polygon(outside[:, :2], fp[1])
    assert in_any.mean() < 0.05


def test_two_room_raster_counts_rooms_and_area():
    scan = simulate(two_room_layout(), seed=0, scanner='surface', n_points=20_000)
    raster, origin = scan.gt_raster(0.05)
    ids, counts = np.unique(raster[raster >= 0], return_counts=True)
    assert list(ids) == [0, 1]
    # each room 3.8 m x 4.8 m of interior floor
    assert counts * 0.05 ** 2 == pytest.approx([3.8 * 4.8] * 2, rel=0.02)


def test_same_seed_same_cloud_and_other_seed_differs():
    a = simulate(two_room_layout(), seed=5, n_points=50_000)
    b = simulate(two_room_layout(), seed=5, n_points=50_000)
    c = simulate(two_room_layout(), seed=6, n_points=50_000)
    assert np.array_equal(a.points, b.points) and np.array_equal(a.gt_labels, b.gt_labels)
    assert len(a.points) != len(c.points) or not np.allclose(a.points, c.points)


def test_rotated_three_room_building_with_sloped_ceiling_and_furniture():
    layout = office_building(seed=3, n_north=2, n_south=0, yaw_deg=27.0, sloped=True,
                             slant_deg=35.0, room_width=(6.0, 7.0), clutter='heavy')
    assert len(layout.rooms) == 3 and len(layout.furniture) >= 6
    scan = simulate(layout, seed=3, n_points=200_000)
    assert 180_000 < len(scan.points) < 220_000
    # ground truth of every labelled point agrees with the footprints (moved to the world)
    world_xy = scan.points[:, :2]
    for room, fp in enumerate(scan.footprints):
        own = scan.gt_labels == room
        assert own.sum() > 10_000
        assert points_in_polygon(world_xy[own], offset_polygon(fp, -0.05)).mean() > 0.995
    # the building is turned: the footprints' edges are not axis-aligned
    edge = np.diff(scan.footprints[0][:2], axis=0)[0]
    angle = np.rad2deg(np.arctan2(edge[1], edge[0])) % 90.0
    assert 5.0 < angle < 85.0
    # sloped ceilings: the top of a room spans more than 0.5 m in height
    z_top = scan.points[scan.gt_labels == 1, 2]
    assert np.percentile(z_top, 99.5) - np.percentile(z_top[z_top > 2.0], 1) > 0.5


def test_ray_casting_occludes_and_density_falls_with_range():
    layout = Layout([Room(np.array([[0, 0], [10, 0], [10, 6], [0, 6]], float), Ceiling(3.0))],
                    furniture=[Furniture('box', np.array([5.0, 3.0]), (1.0, 1.0, 0.0))])
    scan = simulate(layout, seed=0, n_points=200_000,
                    scanner_positions=np.array([[2.0, 3.0, 1.5]]))
    floor = scan.points[np.abs(scan.points[:, 2]) < 0.03]
    # shadow: nothing on the floor just behind the cupboard (x 5.6-6.5, y 2.8-3.2)
    shadow = (floor[:, 0] > 5.7) & (floor[:, 0] < 6.5) & (np.abs(floor[:, 1] - 3.0) < 0.2)
    assert shadow.sum() == 0
    near = np.sum(np.hypot(floor[:, 0] - 2.0, floor[:, 1] - 3.0) < 1.5)
    far = np.sum((floor[:, 0] > 7.5) & (floor[:, 0] < 8.5) & (np.abs(floor[:, 1] - 1.0) < 0.6))
    assert near / (np.pi * 1.5 ** 2) > 10 * far / 1.2      # density per m2 falls with range


def test_missing_scanners_make_a_room_sparse():
    layout = office_building(seed=4, n_north=3, n_south=2, clutter='light')
    full = simulate(layout, seed=4, n_points=100_000)
    part = simulate(layout, seed=4, n_points=100_000, missing_scanners=0.6)
    assert len(part.scanner_positions) < len(full.scanner_positions)
    share_full = np.bincount(full.gt_labels[full.gt_labels >= 0]) / len(full.points)
    share_part = np.bincount(part.gt_labels[part.gt_labels >= 0],
                             minlength=len(share_full)) / len(part.points)
    assert share_part.min() < 0.5 * share_full.min()


def test_demo_building_contract():
    points, gt = make_demo_building(seed=0)
    assert points.dtype == np.float64 and points.shape[1] == 3
    assert gt.dtype == np.int32 and gt.shape == (len(points),)
    assert 2e5 <= len(points) <= 5e5
    rooms = np.unique(gt[gt >= 0])
    assert 5 <= len(rooms) <= 7
    assert points[:, 2].min() > -0.2 and points[:, 2].max() < 4.0     # z up


def test_polygon_helpers():
    square = np.array([[0, 0], [0, 2], [2, 2], [2, 0]], float)        # clockwise
    assert signed_area(offset_polygon(square, 0.5)) == pytest.approx(1.0)
    ell = np.array([[0, 0], [4, 0], [4, 1], [1, 1], [1, 3], [0, 3]], float)
    tri = triangulate_polygon(ell)
    v = ell[tri]
    a, b = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]
    area = 0.5 * np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]).sum()
    assert len(tri) == 4 and area == pytest.approx(signed_area(ell))


def test_bad_arguments_are_clear_errors():
    with pytest.raises(ValueError, match='missing_scanners'):
        simulate(two_room_layout(), missing_scanners=1.0)
    with pytest.raises(ValueError, match='clutter'):
        office_building(clutter='messy')
    with pytest.raises(ValueError, match='scanner kind'):
        ScannerModel(kind='lidar')
    with pytest.raises(ValueError, match='share no wall'):
        Layout([Room(np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)),
                Room(np.array([[5, 5], [6, 5], [6, 6], [5, 6]], float))]).add_door(0, 1)
