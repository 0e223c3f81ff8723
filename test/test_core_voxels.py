"""§3.1 voxelization: the bounding-box grid, the point -> voxel map and busy voxels."""

import numpy as np
import pytest

from room_segmentation.core import SegmentationError, VoxelGrid
from room_segmentation.core.voxel_grid import finite_points, make_grid, occupancy, voxel_indices


def test_grid_spans_the_bounding_box():
    pts = np.array([[1.0, -2.0, 0.5], [2.24, -1.0, 0.5], [1.5, -1.5, 1.49]])
    grid = make_grid(pts, 0.25, 10_000)
    np.testing.assert_array_equal(grid.origin, [1.0, -2.0, 0.5])
    # extents 1.24, 1.0, 0.99 -> floor(extent / 0.25) + 1 voxels
    assert grid.shape == (5, 5, 4)
    assert grid.voxel_size == 0.25
    hi = grid.origin + np.asarray(grid.shape) * grid.voxel_size
    assert (pts.max(axis=0) < hi).all()


def test_grid_is_anchored_at_multiples_of_the_voxel_size():
    rng = np.random.default_rng(4)
    pts = rng.uniform([0.3, -4.1, 0.07], [6.0, 3.0, 2.9], (500, 3))
    grid = make_grid(pts, 0.18, 10**6)
    np.testing.assert_allclose(grid.origin / 0.18, np.round(grid.origin / 0.18), atol=1e-9)
    assert (grid.origin <= pts.min(axis=0)).all()
    assert (grid.origin > pts.min(axis=0) - 0.18).all()
    # a far point moves the corner by whole voxels only: every other point keeps its voxel
    far = make_grid(np.vstack([pts, [[-7.77, -9.1, -1.3]]]), 0.18, 10**6)
    shift = np.round((grid.origin - far.origin) / 0.18).astype(int)
    a = np.floor((pts - grid.origin) / 0.18).astype(int)
    b = np.floor((pts - far.origin) / 0.18).astype(int)
    np.testing.assert_array_equal(b - a, np.broadcast_to(shift, a.shape))


def test_point_to_voxel_map_in_input_order():
    s = 0.5
    pts = np.array([
        [0.0, 0.0, 0.0],      # voxel (0, 0, 0)
        [1.9, 0.2, 0.7],      # (3, 0, 1)
        [0.6, 1.4, 0.1],      # (1, 2, 0)
        [0.4, 0.4, 0.4],      # (0, 0, 0) again
        [2.0, 1.5, 1.0],      # the maximum corner -> (4, 3, 2)
    ])
    grid = make_grid(pts, s, 10_000)
    assert grid.shape == (5, 4, 3)
    lin = voxel_indices(grid, pts)
    expected = [(0, 0, 0), (3, 0, 1), (1, 2, 0), (0, 0, 0), (4, 3, 2)]
    np.testing.assert_array_equal(lin, np.ravel_multi_index(np.array(expected).T, grid.shape))
    busy = occupancy(grid, lin)
    assert busy.shape == grid.shape and busy.dtype == bool
    assert busy.sum() == 4
    for ijk in expected:
        assert busy[ijk]


def test_busy_means_at_least_one_point_random():
    rng = np.random.default_rng(5)
    pts = rng.uniform(0.0, 2.0, size=(300, 3))
    grid = make_grid(pts, 0.3, 10_000)
    busy = occupancy(grid, voxel_indices(grid, pts))
    counts = np.zeros(grid.shape, dtype=int)
    for p in pts:                                    # brute force, one point at a time
        ijk = np.minimum(((p - grid.origin) // 0.3).astype(int), np.asarray(grid.shape) - 1)
        counts[tuple(ijk)] += 1
    np.testing.assert_array_equal(busy, counts >= 1)


def test_voxel_centres_and_cells_agree_with_the_grid():
    grid = VoxelGrid(origin=np.array([1.0, 2.0, 3.0]), voxel_size=0.5, shape=(4, 4, 4))
    np.testing.assert_allclose(grid.centres([[0, 0, 0], [3, 1, 2]]),
                               [[1.25, 2.25, 3.25], [2.75, 2.75, 4.25]])
    np.testing.assert_allclose(grid.cell_centres_xy([[2, 3]]), [[2.25, 3.75]])
    np.testing.assert_array_equal(grid.cell_of_xy([[1.0, 2.0], [1.49, 2.51], [0.9, 4.1]]),
                                  [[0, 0], [0, 1], [-1, 4]])


def test_far_outlier_exceeding_max_voxels_is_refused():
    rng = np.random.default_rng(0)
    pts = rng.uniform(0.0, 5.0, size=(1000, 3))
    pts[17] = [5000.0, 5000.0, 20.0]
    with pytest.raises(SegmentationError) as info:
        make_grid(pts, 0.18, 200_000_000)
    message = str(info.value)
    assert 'max_voxels=200000000' in message and 'outlier' in message
    assert '\n' not in message
    make_grid(pts[:17], 0.18, 200_000_000)           # without the outlier it fits


def test_finite_points_keeps_finite_rows():
    pts = np.array([[0, 0, 0], [np.nan, 1, 1], [1, 1, 1], [1, np.inf, 0], [2, 2, 2.0]])
    finite, keep = finite_points(pts)
    np.testing.assert_array_equal(keep, [True, False, True, False, True])
    np.testing.assert_array_equal(finite, pts[[0, 2, 4]])


@pytest.mark.parametrize('bad', [np.zeros((4, 2)), np.zeros(6), np.array([['a', 'b', 'c']])])
def test_finite_points_rejects_wrong_shape_or_dtype(bad):
    with pytest.raises(SegmentationError, match='points must be'):
        finite_points(bad)
