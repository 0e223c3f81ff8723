"""Uniform noise left out of the occupancy grid (core/noise.py)."""

from core_fixtures import two_room_cloud
import numpy as np
import pytest
from scipy import ndimage
from sklearn.metrics import adjusted_rand_score

from room_segmentation.core import SegmentationParams, segment_rooms
from room_segmentation.core.noise import (
    _box_sum,
    cell_counts,
    noise_cells,
    noise_points,
    noise_statistics,
)
from room_segmentation.core.voxel_grid import cell_keys, make_grid, voxel_indices
from room_segmentation.simulation import office_building, simulate


def test_box_sum_is_the_3x3x3_convolution():
    rng = np.random.default_rng(0)
    a = rng.integers(0, 256, (7, 5, 6)).astype(np.uint8)
    expected = ndimage.convolve(a.astype(np.int64), np.ones((3, 3, 3), np.int64),
                                mode='constant')
    np.testing.assert_array_equal(_box_sum(a, np.uint16), expected)
    busy = a > 200
    np.testing.assert_array_equal(_box_sum(busy, np.uint8),
                                  ndimage.convolve(busy.astype(int), np.ones((3, 3, 3), int),
                                                   mode='constant'))


def test_cell_counts_and_statistics_against_brute_force():
    rng = np.random.default_rng(1)
    shape = (6, 5, 4)
    point_voxel = rng.integers(0, int(np.prod(shape)), 40)
    counts = cell_counts(shape, point_voxel)
    flat = np.zeros(int(np.prod(shape)), int)
    for v in point_voxel:
        flat[v] += 1
    np.testing.assert_array_equal(counts.ravel(), flat)
    share, mean_points = noise_statistics(counts, len(point_voxel))
    lone = busy = 0
    for i, j, k in np.ndindex(shape):
        if counts[i, j, k] == 0:
            continue
        busy += 1
        around = sum(counts[a, b, c] > 0
                     for a in range(max(i - 1, 0), min(i + 2, shape[0]))
                     for b in range(max(j - 1, 0), min(j + 2, shape[1]))
                     for c in range(max(k - 1, 0), min(k + 2, shape[2]))
                     if (a, b, c) != (i, j, k))
        lone += counts[i, j, k] == 1 and around <= 1
    assert share == pytest.approx(lone / busy)
    assert mean_points == pytest.approx(40 / busy)
    # counts saturate at 255 instead of wrapping, and counting in chunks changes nothing
    assert cell_counts((2, 1, 1), np.zeros(300, np.int64))[0, 0, 0] == 255
    np.testing.assert_array_equal(cell_counts(shape, point_voxel, chunk=7), counts)


def _counts(points, grid):
    return cell_counts(grid.shape, voxel_indices(grid, points)), len(points)


def test_uniform_noise_cells_are_found_and_surface_voxels_kept():
    surface, _ = two_room_cloud(seed=2)                  # about 25 points per busy voxel
    rng = np.random.default_rng(2)
    lo, hi = surface.min(axis=0), surface.max(axis=0)
    noise = rng.uniform(lo, hi, (int(0.01 * len(surface)), 3))
    cloud = np.vstack([surface, noise])
    grid = make_grid(cloud, 0.18, 10**7)
    clean_counts, n = _counts(surface, grid)
    # the clean cloud keeps its occupancy: no lone voxels
    assert not noise_cells(clean_counts, n, 0.02, 5.0).any()
    counts, n = _counts(cloud, grid)
    drop = noise_cells(counts, n, 0.02, 5.0)
    # exactly the busy voxels of at most 2 points whose 26 neighbours hold fewer than
    # 2 * min_density points go; so few of them that a voxel expects fewer than one among its
    # 26 neighbours, only those with at most one busy neighbour
    busy = counts > 0
    box = np.ones((3, 3, 3), int)
    around = ndimage.convolve(counts.astype(int), box, mode='constant')
    expected = busy & (counts <= 2) & (around - counts < 10)
    assert 26 * expected.mean() < 1.0
    expected &= ndimage.convolve(busy.astype(int), box, mode='constant') <= 2
    np.testing.assert_array_equal(drop, expected)
    # most noise voxels in mid-air (no surface voxel among the 26 around) are such; those
    # touching a surface stay, where they thicken it by a voxel
    mid_air = busy & (_box_sum(clean_counts > 0, np.uint8) == 0)
    assert mid_air.sum() > 50
    assert drop[mid_air].mean() > 0.6
    assert drop[clean_counts > 0].mean() < 0.01         # hardly any surface voxel does
    # switched off by a share no cloud reaches
    assert not noise_cells(counts, n, 1.0, 5.0).any()


def test_a_sparse_cloud_is_not_taken_for_noise():
    # one point in thirty of the surfaces: lone voxels are sparse surface, not noise
    surface, _ = two_room_cloud(seed=3)
    rng = np.random.default_rng(3)
    sparse = surface[rng.random(len(surface)) < 1 / 30]
    grid = make_grid(sparse, 0.18, 10**7)
    counts, n = _counts(sparse, grid)
    share, mean_points = noise_statistics(counts, n)
    assert share > 0.02 and mean_points < 5.0         # lone voxels, but a sparse cloud
    assert not noise_cells(counts, n, 0.02, 5.0).any()
    noisy, cell = noise_points(sparse, grid.origin, 0.18, grid.shape,
                               voxel_indices(grid, sparse), 0.02, 5.0)
    assert not noisy.any() and cell == 0.0


def _two_rooms_with_uniform_noise(seed, step, share):
    """The two-room surfaces sampled ``step`` apart, with ``share`` of uniform points added."""
    surface, _ = two_room_cloud(seed=seed, step=step)
    rng = np.random.default_rng(seed)
    noise = rng.uniform(surface.min(axis=0), surface.max(axis=0),
                        (int(len(surface) * share), 3))
    cloud = np.vstack([surface, noise])
    return surface, cloud, make_grid(cloud, 0.18, 10**7)


def test_dense_noise_is_found_on_half_voxels():
    # a dense scan (about 40 points per busy voxel) with 2 % uniform points: the noise voxels
    # touch each other, so few are lone at the voxel size; on cells of half a voxel they are
    surface, cloud, grid = _two_rooms_with_uniform_noise(4, 0.02, 0.02)
    point_voxel = voxel_indices(grid, cloud)
    share, mean_points = noise_statistics(cell_counts(grid.shape, point_voxel), len(cloud))
    assert share < 0.02 and mean_points > 20
    noisy, cell = noise_points(cloud, grid.origin, 0.18, grid.shape, point_voxel, 0.02, 5.0)
    assert cell == pytest.approx(0.09)
    # a third of the noise points go (lone on half voxels), and almost no surface point
    assert noisy[len(surface):].mean() > 0.25
    assert noisy[:len(surface)].mean() < 0.001
    # the clean scan is left alone
    clean_voxel = voxel_indices(grid, surface)
    clean, cell = noise_points(surface, grid.origin, 0.18, grid.shape, clean_voxel, 0.02, 5.0)
    assert not clean.any() and cell == 0.0


def test_noise_that_dilutes_the_half_voxels_is_found_by_the_surfaces_density():
    # 10 % uniform points in a small building: on half voxels the noise cells are lone, but
    # so many that the busy half voxels hold fewer than 5 points on average; the cells that
    # hold more than two (the surfaces) hold more than 5, so the noise is found there
    surface, cloud, grid = _two_rooms_with_uniform_noise(5, 0.04, 0.1)
    fine = tuple(2 * d for d in grid.shape)
    halves = cell_counts(fine, cell_keys(cloud, grid.origin, 0.09, fine))
    share, mean_points = noise_statistics(halves, len(cloud))
    assert share > 0.08 and mean_points < 5.0 and halves[halves > 2].mean() > 5.0
    noisy, cell = noise_points(cloud, grid.origin, 0.18, grid.shape, voxel_indices(grid, cloud),
                               0.02, 5.0)
    assert cell == pytest.approx(0.09)
    assert noisy[len(surface):].mean() > 0.5
    assert noisy[:len(surface)].mean() < 0.001


@pytest.mark.slow
def test_uniform_noise_does_not_add_rooms():
    # three rooms and a corridor; 2 % of the points added uniformly in the bounding box
    layout = office_building(seed=1, n_north=2, n_south=1)
    scan = simulate(layout, seed=0, n_points=150_000)
    rng = np.random.default_rng(0)
    lo, hi = scan.points.min(axis=0), scan.points.max(axis=0)
    cloud = np.vstack([scan.points, rng.uniform(lo, hi, (len(scan.points) // 50, 3))])
    inside = scan.gt_labels >= 0
    seg = segment_rooms(cloud)
    assert seg.n_rooms == 4
    labels = seg.labels[:len(scan.points)]
    assert adjusted_rand_score(scan.gt_labels[inside], labels[inside]) >= 0.9
    # without the step the noise makes pockets and pieces of rooms
    raw = segment_rooms(cloud, SegmentationParams(noise_lone_share=0.0))
    assert raw.n_rooms > 4


def test_sparse_walls_of_a_cloud_with_sparse_noise_are_kept():
    # dense floor and ceiling, walls with a point or two per voxel (as in an extruded map's
    # scan), 0.5 % of uniform points in a box a little larger than the building: the cloud
    # is noisy, and the sparse wall voxels, which continue in busy neighbours along the wall,
    # stay, while the noise voxels in mid-air go
    surface, _ = two_room_cloud(seed=6, step=0.03)
    rng = np.random.default_rng(6)
    on_wall = (surface[:, 2] > 0.1) & (surface[:, 2] < 2.4)
    surface = surface[~on_wall | (rng.random(len(surface)) < 1 / 40)]
    lo, hi = surface.min(axis=0) - 1.5, surface.max(axis=0) + 1.5
    cloud = np.vstack([surface, rng.uniform(lo, hi, (len(surface) // 200, 3))])
    grid = make_grid(cloud, 0.18, 10**7)
    clean_counts, _ = _counts(surface, grid)
    counts, n = _counts(cloud, grid)
    share, mean_points = noise_statistics(counts, n)
    assert share > 0.02 and mean_points > 5.0              # taken for noisy
    drop = noise_cells(counts, n, 0.02, 5.0)
    walls = clean_counts > 0
    walls[:, :, :2] = walls[:, :, -2:] = False
    sparse_walls = walls & (clean_counts <= 2)
    assert sparse_walls.sum() > 300
    assert drop[sparse_walls].mean() < 0.05
    mid_air = (counts > 0) & (_box_sum(clean_counts > 0, np.uint8) == 0)
    assert mid_air.sum() > 50 and drop[mid_air].mean() > 0.95
    # the rule without the neighbour count (denser noise) takes most of these walls too
    around = _box_sum(counts, np.uint16) - counts
    assert ((counts <= 2) & (around < 10))[sparse_walls].mean() > 0.4
