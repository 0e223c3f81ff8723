"""End to end on simulated buildings with ground truth (issue 2's acceptance cases)."""

from pathlib import Path

import numpy as np
import pytest
from sklearn.metrics import adjusted_rand_score

from room_segmentation.core import SegmentationParams, segment_rooms
from room_segmentation.evaluation.metrics import floor_metrics, rasterize_labels, sample_cell_map
from room_segmentation.simulation import (
    Ceiling,
    Layout,
    Room,
    ScannerModel,
    office_building,
    place_scanners,
    simulate,
    two_room_layout,
)
from room_segmentation.simulation.floor_plans import floor_plan_building


def _score(scan):
    seg = segment_rooms(scan.points)
    inside = scan.gt_labels >= 0
    ari = adjusted_rand_score(scan.gt_labels[inside], seg.labels[inside])
    n_true = len(np.unique(scan.gt_labels[inside]))
    return seg, ari, n_true


@pytest.mark.slow
@pytest.mark.parametrize('seed', [0, 1])
def test_two_room_building(seed):
    scan = simulate(two_room_layout(), seed=seed, n_points=150_000)
    seg, ari, n_true = _score(scan)
    assert n_true == 2
    assert seg.n_rooms == 2
    assert ari >= 0.9
    # every point that lies in a room gets a room
    assert np.mean(seg.labels[scan.gt_labels >= 0] >= 0) > 0.99


@pytest.mark.slow
@pytest.mark.parametrize('seed', [0, 1])
def test_three_rooms_rotated_sloped_furnished(seed):
    # two rooms and a corridor, the whole building at 33 deg, sloped ceilings, furniture
    layout = office_building(seed=seed, n_north=2, n_south=0, yaw_deg=33.0, sloped=True,
                             clutter='normal', corridor_width=2.0)
    scan = simulate(layout, seed=seed, n_points=150_000)
    seg, ari, n_true = _score(scan)
    assert n_true == 3
    assert seg.n_rooms == 3
    assert ari >= 0.9
    # the walls are not axis-aligned: dom1 must follow the building, not x or y
    dom1 = seg.dominant_directions[0]
    angle = np.degrees(np.arctan2(dom1[1], dom1[0])) % 90.0
    assert min(abs(angle - 33.0), abs(angle - 33.0 + 90), abs(angle - 33.0 - 90)) < 4.0



@pytest.mark.slow
def test_rooms_that_open_onto_one_another_without_a_corridor():
    # two slanted, turned floor plans (walls at 65-115 deg), rooms joined by doors directly,
    # some by double doors; 14 rooms in all: at most one room error, mean IoU 85 %
    errors, iou, rooms = 0, [], 0
    for seed in (1, 2):
        layout = floor_plan_building(seed=seed, slant_deg=25.0, yaw_deg=15.0, width=(9, 11),
                                     depth=(7, 9))
        scan = simulate(layout, seed=seed, n_points=200_000)
        seg = segment_rooms(scan.points)
        raster, origin = scan.gt_raster(0.05)
        m = floor_metrics(raster, rasterize_labels(scan.points[:, :2], seg.labels, origin,
                                                   0.05, raster.shape))
        errors += m.room_errors
        rooms += m.n_gt_rooms
        iou.append(m.iou_mean_gt)
    assert rooms == 14
    assert errors <= 1
    assert np.mean(iou) >= 85.0


@pytest.mark.slow
def test_the_wall_between_rooms_of_different_heights_is_no_floor():
    # ceilings 2.8 and 2.9 m: the interior continues over the lower room's ceiling, above the
    # stacks of its wall faces; the room map must not run over them (it would join the rooms
    # along the wall)
    rooms = [Room(np.array([[0, 0], [3, 0], [3, 4], [0, 4]], float), Ceiling(2.8), 'low'),
             Room(np.array([[3, 0], [8, 0], [8, 4], [3, 4]], float), Ceiling(2.9), 'high')]
    layout = Layout(rooms, outline=np.array([[0, 0], [8, 0], [8, 4], [0, 4]], float))
    door = layout.add_door(0, 1, along=0.3)
    scan = simulate(layout, seed=2, n_points=150_000)

    def cells_on_the_wall(seg):
        ij = np.argwhere(seg.room_map >= 0)
        xy = seg.grid.cell_centres_xy(ij)
        on_line = np.abs(xy[:, 0] - 3.0) < 0.2         # the wall and the voxel on its face
        return int((on_line & (np.abs(xy[:, 1] - door.centre[1]) > 0.8)).sum())

    seg = segment_rooms(scan.points)
    assert seg.n_rooms == 2
    assert cells_on_the_wall(seg) == 0
    # without the rule the wall's stacks are cells of the map
    assert cells_on_the_wall(segment_rooms(
        scan.points, params=SegmentationParams(wall_stack_height=0.0))) >= 10

@pytest.mark.slow
def test_office_scanned_by_a_robot_lidar_with_a_narrow_field_of_view():
    # a 16-beam lidar (+-15 deg) at 0.5 m on a robot: it sees the walls near it only up to
    # about 1 m and no ceiling inside the rooms; the open wall tops are carried up
    # (open_wall_min_height), otherwise the free space above the walls joins the rooms
    layout = office_building(seed=1, n_north=2, n_south=1)
    positions = place_scanners(layout, np.random.default_rng(1), per_room_area=8.0)
    positions[:, 2] = 0.5
    lidar = ScannerModel(min_elevation_deg=-15.0, max_elevation_deg=15.0)
    scan = simulate(layout, seed=1, n_points=300_000, scanner=lidar,
                    scanner_positions=positions)
    seg, ari, n_true = _score(scan)
    assert n_true == 4
    assert seg.n_rooms == 4
    assert ari >= 0.85


DATA = Path(__file__).resolve().parents[2] / 'shared' / 'data'


@pytest.mark.slow
@pytest.mark.skipif(not (DATA / 'ipa_room_segmentation').is_dir(),
                    reason='shared data not present')
def test_a_library_scanned_by_a_robot_lidar_keeps_its_thin_walls():
    # the ipa NLB map (56 rooms along a ring corridor, walls one or two pixels thick),
    # extruded and scanned by a -25..15 deg lidar at 0.8 m. Such a lidar hits the far face of
    # a thin wall at every height it reaches; those hits beside the wall's top looked like the
    # ceiling it meets, and the walls between rooms were not carried up. With the line length
    # (open_wall_min_length) 11 of the 56 rooms come out wrong on this draw, 15 without
    # (bench/scanners.py: 11 against 15 on the suite's draw)
    from room_segmentation.evaluation.metrics import evaluate_points
    from room_segmentation.simulation.maps import ExtrusionParams, extrude_map

    folder = DATA / 'ipa_room_segmentation' / 'test_maps'
    params = ExtrusionParams(area_per_scanner=8.0, length_per_scanner=4.0, scanner_height=0.8)
    scan = extrude_map(folder / 'NLB.png', folder / 'NLB_gt_segmentation.png', 'ipa', seed=0,
                       params=params,
                       scanner=ScannerModel(min_elevation_deg=-25.0, max_elevation_deg=15.0))
    errors = {}
    for length in (2.5, 0.0):
        seg = segment_rooms(scan.points, SegmentationParams(open_wall_min_length=length))
        m = evaluate_points(scan.points, seg.labels, scan.gt_raster, scan.origin,
                            scan.resolution, gt_labels=scan.gt_labels)
        assert m.n_gt_rooms == 56
        errors[length] = m.room_errors
    assert errors[2.5] <= 12
    assert errors[0.0] >= errors[2.5] + 3


@pytest.mark.slow
def test_office_whose_floor_was_left_out():
    # a mapping stack removed the ground before publishing the map: no point within 0.1 m of
    # the floor. Eq. (1) weighs the floor most, so without a floor laid at the walls' feet
    # (missing_floor_min_height) the rooms are not interior and come out wrong
    scan = simulate(office_building(seed=1, n_north=2, n_south=1), seed=1, n_points=200_000)
    keep = scan.points[:, 2] > scan.points[:, 2].min() + 0.1
    points, gt = scan.points[keep], scan.gt_labels[keep]
    inside = gt >= 0
    seg = segment_rooms(points)
    assert len(np.unique(gt[inside])) == 4
    assert seg.n_rooms == 4
    assert adjusted_rand_score(gt[inside], seg.labels[inside]) >= 0.85
    paper = segment_rooms(points, SegmentationParams(missing_floor_min_height=0.0))
    assert adjusted_rand_score(gt[inside], paper.labels[inside]) < 0.6


@pytest.mark.slow
def test_office_cut_to_a_band_of_walls():
    # a band of heights (0.1-2.0 m above the floor) cut out for a 2D costmap: walls and
    # furniture, neither floor nor ceiling. A floor is laid inside the walls
    # (walls_only_min_share); without it nothing is interior but the space over furniture
    scan = simulate(office_building(seed=1, n_north=2, n_south=1), seed=1, n_points=200_000)
    keep = np.abs(scan.points[:, 2] - (scan.points[:, 2].min() + 1.05)) < 0.95
    points, gt = scan.points[keep], scan.gt_labels[keep]
    inside = gt >= 0
    seg = segment_rooms(points)
    assert seg.n_rooms == 4 == len(np.unique(gt[inside]))
    assert adjusted_rand_score(gt[inside], seg.labels[inside]) >= 0.9
    # the room map answers for the whole floor, not only next to the walls' points
    raster, origin = scan.gt_raster(0.05)
    answers = sample_cell_map(seg.room_map_within(0.3), seg.grid.origin[:2],
                              seg.grid.voxel_size, raster.shape, origin, 0.05)
    metrics = floor_metrics(raster, answers)
    assert metrics.room_errors == 0 and metrics.iou_mean_gt >= 90.0
    paper = segment_rooms(points, SegmentationParams(missing_floor_min_height=0.0))
    assert adjusted_rand_score(gt[inside], paper.labels[inside]) < 0.5


@pytest.mark.slow
def test_labels_follow_input_order_and_nan_rows():
    scan = simulate(two_room_layout(), seed=0, n_points=100_000)
    reference = segment_rooms(scan.points).labels
    perm = np.random.default_rng(0).permutation(len(scan.points))
    pts = scan.points[perm].copy()
    pts[::97] = np.nan
    seg = segment_rooms(pts)
    assert seg.labels.shape == (len(pts),)
    assert np.all(seg.labels[::97] == -1)
    finite = np.isfinite(pts).all(axis=1)
    same = seg.labels[finite] == reference[perm][finite]
    assert same.mean() > 0.99
