"""Map extrusion: a 2D map with room ground truth becomes a 3D scan keeping rooms and areas."""

from pathlib import Path

import numpy as np
from PIL import Image
import pytest

from room_segmentation.simulation import ScannerModel
from room_segmentation.simulation.maps import (
    RESOLUTION,
    ExtrusionParams,
    classify_occupied,
    extrude_map,
    read_ground_truth,
    read_occupancy,
    rectangles,
    room_boundary_band,
)

DATA = Path(__file__).resolve().parents[2] / 'shared' / 'data'


def _two_room_images(tmp_path: Path) -> tuple[Path, Path, Path]:
    """A 10 m x 5 m ipa-style plan: two rooms, a door, a table blob; plus its ground truth."""
    grey = np.full((100, 200), 180, np.uint8)          # unknown outside (rows = y down)
    grey[5:95, 5:195] = 0                               # outer walls 0.2 m thick
    grey[9:91, 9:191] = 255
    grey[9:91, 98:102] = 0                              # dividing wall at x = 5 m
    grey[40:58, 98:102] = 255                           # a 0.9 m door
    grey[20:26, 40:48] = 0                              # a 0.3 m x 0.4 m table
    gt = grey.copy()
    gt[gt == 180] = 0
    gt[20:26, 40:48] = 255                              # furniture is room floor in the GT
    gt[40:58, 98:102] = 0                               # the door closed by a black line
    colour = np.zeros((100, 200, 3), np.uint8)
    colour[9:91, 9:98] = (200, 30, 30)
    colour[9:91, 102:191] = (30, 200, 30)
    paths = tmp_path / 'map.png', tmp_path / 'map_gt.png', tmp_path / 'map_gt_rgb.png'
    Image.fromarray(grey).save(paths[0])
    Image.fromarray(gt).save(paths[1])
    Image.fromarray(colour).save(paths[2])
    return paths


def test_extrusion_keeps_room_count_and_area(tmp_path):
    map_png, gt_png, _ = _two_room_images(tmp_path)
    scan = extrude_map(map_png, gt_png, 'ipa', seed=0)
    assert scan.n_rooms == 2
    ids, counts = np.unique(scan.gt_raster[scan.gt_raster >= 0], return_counts=True)
    # 82 rows x 89 columns and 82 x 89 of free floor in the ground truth
    assert counts.tolist() == [82 * 89, 82 * 89]
    assert counts * RESOLUTION ** 2 == pytest.approx([18.245, 18.245])
    # raster orientation: room 0 is the west room (x < 5 m), y is up
    xs = np.nonzero(scan.gt_raster == 0)[0]
    assert xs.max() * RESOLUTION < 5.0
    # every room gets points, walls reach the ceiling, the table is low furniture
    labels = scan.gt_labels
    assert np.sum(labels == 0) > 10_000 and np.sum(labels == 1) > 10_000
    p = scan.points
    assert p[:, 2].max() == pytest.approx(2.6, abs=0.05)
    table = (p[:, 0] > 2.0) & (p[:, 0] < 2.4) & (p[:, 1] > 3.7) & (p[:, 1] < 4.0)
    assert table.any()
    assert not np.any((p[table, 2] > 0.85) & (p[table, 2] < 2.5))  # 0.8 m top, then ceiling
    # every labelled point lies over a cell of its own room (or within the snap distance)
    ij = np.clip(np.floor(p[:, :2] / RESOLUTION).astype(int), 0, None)
    ij[:, 0] = np.minimum(ij[:, 0], scan.gt_raster.shape[0] - 1)
    ij[:, 1] = np.minimum(ij[:, 1], scan.gt_raster.shape[1] - 1)
    cell_room = scan.gt_raster[ij[:, 0], ij[:, 1]]
    lab = labels >= 0
    agree = (cell_room[lab] == labels[lab]) | (cell_room[lab] < 0)
    assert agree.mean() > 0.999


def test_a_robot_lidar_scans_the_extruded_map_from_its_own_height(tmp_path):
    map_png, gt_png, _ = _two_room_images(tmp_path)
    tripods = extrude_map(map_png, gt_png, 'ipa', seed=0)
    params = ExtrusionParams(scanner_height=0.5, area_per_scanner=8.0, length_per_scanner=4.0)
    lidar = ScannerModel(min_elevation_deg=-15.0, max_elevation_deg=15.0)
    robot = extrude_map(map_png, gt_png, 'ipa', seed=0, params=params, scanner=lidar)
    np.testing.assert_allclose(robot.scanner_positions[:, 2], 0.5)
    assert len(robot.scanner_positions) > len(tripods.scanner_positions)
    # +15 deg from 0.5 m meets the 2.6 m ceiling only 7.8 m away: in these 4.5 m rooms the
    # lidar sees the ceiling only through the door, the tripods see it everywhere
    assert np.mean(tripods.points[:, 2] > 2.5) > 0.3
    assert np.mean(robot.points[:, 2] > 2.5) < 0.01
    assert robot.n_rooms == 2


def test_rose2_colour_ground_truth_and_one_pixel_shift(tmp_path):
    map_png, _, gt_rgb = _two_room_images(tmp_path)
    colour = np.asarray(Image.open(gt_rgb))[:, 1:]      # one column narrower
    Image.fromarray(np.ascontiguousarray(colour)).save(gt_rgb)
    free, _ = read_occupancy(map_png, 'ipa')
    raster = read_ground_truth(gt_rgb, 'rose2', shape=free.shape, free=free)
    assert raster.shape == free.shape
    assert len(np.unique(raster[raster >= 0])) == 2
    # shifted back onto the floor: only the 6 x 8 px table lies off the free cells
    assert ((raster >= 0) & ~free).sum() == 48


def test_furniture_blobs_and_rectangles():
    occ = np.zeros((100, 100), bool)
    occ[0:100, 0:4] = True                              # a wall, 5 m long
    occ[50:54, 50:56] = True                            # a small blob
    walls, furniture = classify_occupied(occ)
    assert walls[:, :4].all() and not walls[50:54, 50:56].any()
    assert furniture[50:54, 50:56].all()
    rects = rectangles(occ)
    cover = np.zeros_like(occ)
    for i0, j0, i1, j1 in rects:
        assert not cover[i0:i1, j0:j1].any()            # disjoint
        cover[i0:i1, j0:j1] = True
    assert np.array_equal(cover, occ) and len(rects) == 2


def test_dotted_walls_on_room_boundaries_stay_walls():
    # two rooms side by side (x < 50 | x >= 52, 1 px unlabelled line between), a table hole
    gt = np.full((102, 60), -1, dtype=np.int32)
    gt[1:50, 1:59] = 0
    gt[52:101, 1:59] = 1
    gt[20:26, 20:30] = -1                               # a table left out by the annotator
    occ = np.zeros(gt.shape, bool)
    occ[50:52, 5:55:6] = True                           # a dotted wall between the rooms
    occ[20:26, 20:30] = True                            # the table
    band = room_boundary_band(gt, 0.2)
    assert band[50, 30] and band[0, 30] and not band[23, 25] and not band[25, 40]
    walls, furniture = classify_occupied(occ, gt=gt)
    assert walls[50:52, 5:55:6].all() and not walls[20:26, 20:30].any()
    assert furniture[20:26, 20:30].all()
    without, _ = classify_occupied(occ)                 # blob rules alone: all furniture
    assert not without.any()


def test_desk_rows_inside_a_room_of_a_broken_wall_map_are_furniture():
    # a SLAM map's walls in short pieces (2 x 0.3 m, 0.6 m2 each), so the largest blob is
    # small; a desk row outlined by the laser (2.5 x 0.6 m, 0.58 m2) in the middle of room 0
    gt = np.full((126, 90), -1, dtype=np.int32)
    gt[6:60, 6:84] = 0
    gt[66:120, 6:84] = 1
    occ = np.zeros(gt.shape, bool)
    for j0 in (6, 50):                                  # the wall between the rooms, broken
        occ[60:66, j0:j0 + 40] = True
    for i0 in (10, 70):                                 # an outer wall, broken
        occ[i0:i0 + 40, 0:6] = True
    desk = np.zeros_like(occ)
    desk[20:32, 30:80] = True
    desk[22:30, 32:78] = False                          # a closed outline, hollow inside
    occ |= desk
    walls, furniture = classify_occupied(occ, gt=gt)
    assert furniture[desk].all() and not walls[desk].any()
    assert walls[occ & ~desk].all()
    without, _ = classify_occupied(occ)                 # the area rule alone: desk = wall
    assert without[desk].all()


def test_bad_inputs_are_clear_errors(tmp_path):
    map_png, gt_png, _ = _two_room_images(tmp_path)
    with pytest.raises(ValueError, match='map format'):
        extrude_map(map_png, gt_png, 'ros')
    with pytest.raises(ValueError, match='cannot read'):
        extrude_map(tmp_path / 'missing.png', gt_png, 'ipa')
    small = tmp_path / 'small.png'
    Image.fromarray(np.zeros((10, 10), np.uint8)).save(small)
    with pytest.raises(ValueError, match='differ'):
        extrude_map(map_png, small, 'ipa')


@pytest.mark.slow
@pytest.mark.skipif(not (DATA / 'rose2_luperto').is_dir(), reason='shared data not present')
def test_real_rose2_map_keeps_its_rooms():
    folder = DATA / 'rose2_luperto' / 'full_maps' / 'freiburg_building101'
    scan = extrude_map(folder / '0_Map.png', folder / 'gt_used.png', 'rose2', seed=0)
    assert scan.n_rooms == 10
    assert len(np.unique(scan.gt_labels[scan.gt_labels >= 0])) == 10
    assert 1e5 < len(scan.points) < 2e6


def test_doorway_lintels_span_narrow_gaps_only():
    from room_segmentation.simulation.maps import doorway_lintels

    walls = np.zeros((100, 60), dtype=bool)
    walls[:, 30:34] = True
    walls[20:38, 30:34] = False          # a 0.9 m door
    walls[60:90, 30:34] = False          # a 1.5 m opening: no lintel
    lintel = doorway_lintels(walls, 1.2)
    assert lintel[20:38, 30:34].all()
    assert not lintel[60:90].any()
    assert not (lintel & walls).any()
    # a door in a diagonal wall
    diagonal = np.eye(80, dtype=bool) | np.eye(80, k=1, dtype=bool)
    diagonal[30:45] = False
    lintel = doorway_lintels(diagonal, 1.2)
    # (the lintel may overhang the jambs by its 0.1 m widening)
    assert lintel[30:45].any() and not lintel[:28].any() and not lintel[47:].any()
    assert not doorway_lintels(walls, 0.0).any()


@pytest.mark.parametrize('width, expected', [(0.9, True), (1.5, False)])
def test_doorway_lintels_in_a_wall_at_30_degrees(width, expected):
    from room_segmentation.simulation.maps import doorway_lintels

    i, j = np.mgrid[0:200, 0:200]
    along = (i - 100) * np.cos(np.radians(30)) + (j - 100) * np.sin(np.radians(30))
    across = -(i - 100) * np.sin(np.radians(30)) + (j - 100) * np.cos(np.radians(30))
    walls = (np.abs(across) <= 1.5) & (np.abs(along) > width / RESOLUTION / 2)
    door = (np.abs(across) <= 1.5) & ~walls
    lintel = doorway_lintels(walls, 1.2)
    if expected:
        assert lintel[door].mean() > 0.9 and lintel[door & (np.abs(across) <= 0.5)].all()
        assert not lintel[np.abs(across) > 4].any()     # nothing spills into the rooms
    else:
        assert not lintel.any()


def test_benchmark_map_loader_density_and_scan_draw(tmp_path):
    from room_segmentation.evaluation.suites import MapLoader

    map_png, gt_png, _ = _two_room_images(tmp_path)
    base = MapLoader(map_png, gt_png, 'ipa', seed=0)()
    half = MapLoader(map_png, gt_png, 'ipa', seed=0, points_per_m2=600.0)()
    other = MapLoader(map_png, gt_png, 'ipa', seed=1000)()
    # the density is points per m2 of free floor: half of it, half the points
    assert len(half.points) == pytest.approx(len(base.points) / 2, rel=0.05)
    # another draw: the same building and ground truth, other rays
    np.testing.assert_array_equal(other.gt_raster, base.gt_raster)
    assert len(other.points) == pytest.approx(len(base.points), rel=0.02)
    assert not np.allclose(other.points[:500], base.points[:500])


@pytest.mark.skipif(not (DATA / 'ipa_room_segmentation').is_dir(),
                    reason='shared data not present')
def test_the_ipa_variant_left_out_is_drawn_at_another_scale():
    from room_segmentation.evaluation.suites import IPA_VARIANTS_LEFT_OUT

    folder = DATA / 'ipa_room_segmentation' / 'test_maps'
    name = 'lab_b_scan_furnitures_trashbins'
    assert 'scale' in IPA_VARIANTS_LEFT_OUT[name]
    small = np.array(Image.open(folder / f'{name}.png')).shape[:2]
    gt = np.array(Image.open(folder / 'lab_b_scan_gt_segmentation.png')).shape[:2]
    assert np.allclose(np.divide(small, gt), 2 / 3, atol=0.005)
    with pytest.raises(ValueError, match='differ'):
        extrude_map(folder / f'{name}.png', folder / 'lab_b_scan_gt_segmentation.png', 'ipa')
    assert not (folder / 'lab_d_scan_furnitures_trashbins.png').exists()
