"""§3.1 voxelization: the bounding-box grid, the point -> voxel map and busy voxels."""

import numpy as np
import pytest

from room_segmentation.core import SegmentationError, VoxelGrid
from room_segmentation.core.voxel_grid import (
    cell_keys,
    column_bounds,
    finite_points,
    make_grid,
    occupancy,
    voxel_indices,
)


def test_grid_spans_the_bounding_box():
    pts = np.array([[1.0, -2.0, 0.5], [2.24, -1.0, 0.5], [1.5, -1.5, 1.49]])
    grid = make_grid(pts, 0.25, 10_000)
    # x, y at multiples of 0.25; z a quarter voxel under the lowest surface (here z = 0.5)
    np.testing.assert_allclose(grid.origin, [1.0, -2.0, 0.5 - 0.0625])
    # extents 1.24, 1.0, 1.0525 -> floor(extent / 0.25) + 1 voxels
    assert grid.shape == (5, 5, 5)
    assert grid.voxel_size == 0.25
    hi = grid.origin + np.asarray(grid.shape) * grid.voxel_size
    assert (pts.max(axis=0) < hi).all()


def _room_box(rng, n=20000, noise=0.01):
    """Floor (z = 0.07) and ceiling (z = 2.9) of a 6 x 7 m room and its four walls."""
    pts = rng.uniform([0.3, -4.1, 0.07], [6.3, 2.9, 2.9], (n, 3))
    side = rng.integers(0, 4, n)
    pts[side == 0, 2] = 0.07
    pts[side == 1, 2] = 2.9
    pts[side == 2, 0] = rng.choice([0.3, 6.3], int((side == 2).sum()))
    pts[side == 3, 1] = rng.choice([-4.1, 2.9], int((side == 3).sum()))
    return pts + rng.normal(0, noise, pts.shape)


def test_grid_is_anchored_at_multiples_of_the_voxel_size_and_at_the_floor():
    rng = np.random.default_rng(4)
    pts = _room_box(rng)
    grid = make_grid(pts, 0.18, 10**6, phase='origin')
    xy = grid.origin[:2]
    np.testing.assert_allclose(xy / 0.18, np.round(xy / 0.18), atol=1e-9)
    assert (grid.origin <= pts.min(axis=0)).all()
    assert (grid.origin > pts.min(axis=0) - 0.18).all()
    # every floor point (noise 1 cm) is in the lowest layer
    layer = np.floor((pts[:, 2] - grid.origin[2]) / 0.18).astype(int)
    floor = np.abs(pts[:, 2] - 0.07) < 0.05
    assert (layer[floor] == 0).all()
    # stray points 0.5 m under the floor add layers below it but keep the floor's layer
    strays = np.column_stack([rng.uniform(1, 5, 5), rng.uniform(-3, 2, 5), np.full(5, -0.43)])
    low = make_grid(np.vstack([pts, strays]), 0.18, 10**6, phase='origin')
    added = (grid.origin[2] - low.origin[2]) / 0.18
    assert added >= 2 and added == pytest.approx(round(added))
    # a far point moves the corner by whole voxels only: every other point keeps its voxel
    far = make_grid(np.vstack([pts, [[-7.77, -9.1, -1.3]]]), 0.18, 10**6, phase='origin')
    shift = np.round((grid.origin - far.origin) / 0.18).astype(int)
    a = np.floor((pts - grid.origin) / 0.18).astype(int)
    b = np.floor((pts - far.origin) / 0.18).astype(int)
    np.testing.assert_array_equal(b - a, np.broadcast_to(shift, a.shape))


def test_wall_phase_puts_each_wall_in_one_column_and_moves_with_the_cloud():
    rng = np.random.default_rng(6)
    pts = _room_box(rng, noise=0.003)
    grid = make_grid(pts, 0.18, 10**6)                       # phase='walls'
    walls = np.abs(pts[:, 2] - 1.4) < 0.5
    for axis, faces in ((0, (0.3, 6.3)), (1, (-4.1, 2.9))):
        for face in faces:
            on = walls & (np.abs(pts[:, axis] - face) < 0.02)
            column = np.floor((pts[on, axis] - grid.origin[axis]) / 0.18)
            assert len(np.unique(column)) == 1, (axis, face)
    # translated by whole steps of voxel_size / 6: the same voxels, point for point
    shift = np.array([0.09, -0.15, 0.4])
    moved = make_grid(pts + shift, 0.18, 10**6)
    np.testing.assert_allclose(moved.origin - grid.origin, shift, atol=1e-9)
    assert moved.shape == grid.shape
    np.testing.assert_array_equal(voxel_indices(moved, pts + shift), voxel_indices(grid, pts))


def test_point_to_voxel_map_in_input_order():
    s = 0.5                   # z layers start at -0.125: a quarter voxel under the floor z = 0
    pts = np.array([
        [0.0, 0.0, 0.0],      # voxel (0, 0, 0)
        [1.9, 0.2, 0.7],      # (3, 0, 1)
        [0.6, 1.4, 0.1],      # (1, 2, 0)
        [0.4, 0.4, 0.3],      # (0, 0, 0) again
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


def test_finite_points_keeps_huge_finite_rows_whose_sum_overflows():
    pts = np.array([[1e308, 1e308, 1e308], [1, np.nan, 1], [-1e308, -1e308, 0.0], [np.inf, 0, 0]])
    finite, keep = finite_points(pts)
    np.testing.assert_array_equal(keep, [True, False, True, False])
    np.testing.assert_array_equal(finite, pts[[0, 2]])


@pytest.mark.parametrize('bad', [np.zeros((4, 2)), np.zeros(6), np.array([['a', 'b', 'c']])])
def test_finite_points_rejects_wrong_shape_or_dtype(bad):
    with pytest.raises(SegmentationError, match='points must be'):
        finite_points(bad)


def test_cell_keys_and_bounds_against_brute_force():
    rng = np.random.default_rng(4)
    pts = rng.uniform(-3.0, 9.0, (5000, 3))
    lo, hi = column_bounds(pts)
    np.testing.assert_array_equal(lo, pts.min(axis=0))
    np.testing.assert_array_equal(hi, pts.max(axis=0))
    origin, cell, dims = np.array([-1.0, 0.5, -2.0]), 0.37, (20, 17, 25)
    ijk = np.clip(np.floor((pts - origin) / cell).astype(np.int64), 0, np.array(dims) - 1)
    np.testing.assert_array_equal(cell_keys(pts, origin, cell, dims),
                                  np.ravel_multi_index(tuple(ijk.T), dims))
