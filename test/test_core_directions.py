"""§3.1 dominant directions (MMF-style spherical k-means on normals), never folded mod 90."""

from core_fixtures import wall_patches
import numpy as np
import pytest

from room_segmentation.core import SegmentationParams
from room_segmentation.core.directions import (
    YAW_STEP_DEG,
    dominant_directions,
    estimate_dominant_directions,
    estimate_normals,
    largest_planes,
    refine_axes,
    snap_yaw,
    spherical_axis_kmeans,
    up_axis_warning,
)
from room_segmentation.core.pipeline import check_up_axis


def yaw_deg(v):
    """Yaw of a horizontal axis in [0, 180) [deg]."""
    return float(np.degrees(np.arctan2(v[1], v[0])) % 180.0)


def axis_angle_deg(a, b):
    """Angle between two undirected yaws [deg], in [0, 90]."""
    d = abs(a - b) % 180.0
    return min(d, 180.0 - d)


def floor_and_ceiling(lo, hi, rng, step=0.1):
    x, y = np.meshgrid(np.arange(lo, hi, step), np.arange(lo, hi, step))
    xy = np.column_stack([x.ravel(), y.ravel()])
    return np.concatenate([np.column_stack([xy, np.zeros(len(xy))]),
                           np.column_stack([xy, np.full(len(xy), 2.5)])]) \
        + rng.normal(0, 0.003, (2 * len(xy), 3))


def cloud_with_walls(yaws_and_lengths, seed=0):
    rng = np.random.default_rng(seed)
    parts = [wall_patches(yaw, offsets=(-2.0, 2.0), length=length, height=2.5, rng=rng)
             for yaw, length in yaws_and_lengths]
    parts.append(floor_and_ceiling(-2.5, 2.5, rng))
    return np.concatenate(parts)


def found_yaws(points, seed=0):
    dom = estimate_dominant_directions(points, SegmentationParams(random_seed=seed),
                                       np.random.default_rng(seed))
    assert dom.shape == (2, 3)
    np.testing.assert_allclose(dom[:, 2], 0.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(dom, axis=1), 1.0)
    return yaw_deg(dom[0]), yaw_deg(dom[1])


@pytest.mark.parametrize('yaw', [23.0, 61.0, 137.0])
def test_rotated_rectangular_room(yaw):
    # the longer walls (normal at `yaw`) dominate, so dom1 is their normal
    d1, d2 = found_yaws(cloud_with_walls([(yaw, 5.0), (yaw + 90.0, 3.0)]))
    assert axis_angle_deg(d1, yaw) < 3.0
    assert axis_angle_deg(d2, yaw + 90.0) < 3.0


def test_non_orthogonal_walls_are_not_folded_mod_90():
    d1, d2 = found_yaws(cloud_with_walls([(0.0, 5.0), (50.0, 3.5)]))
    assert axis_angle_deg(d1, 0.0) < 3.0
    assert axis_angle_deg(d2, 50.0) < 3.0          # a single yaw mod 90 would give 90 or 140


def test_non_orthogonal_walls_any_order():
    d1, d2 = found_yaws(cloud_with_walls([(110.0, 3.0), (160.0, 5.0)]), seed=4)
    assert axis_angle_deg(d1, 160.0) < 3.0
    assert axis_angle_deg(d2, 110.0) < 3.0


def noisy_axes(axes_deg_tilt, per_axis, noise, rng):
    """Unit normals scattered around given axes, with random signs (n and -n are one axis)."""
    out = []
    for yaw, tilt in axes_deg_tilt:
        y, t = np.radians(yaw), np.radians(tilt)
        axis = np.array([np.cos(t) * np.cos(y), np.cos(t) * np.sin(y), np.sin(t)])
        n = axis + rng.normal(0, noise, (per_axis, 3))
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        out.append(n * rng.choice([-1.0, 1.0], size=(per_axis, 1)))
    return np.concatenate(out)


def test_spherical_axis_kmeans_recovers_more_than_three_axes():
    rng = np.random.default_rng(1)
    truth = [(0.0, 90.0), (10.0, 0.0), (55.0, 0.0), (100.0, 0.0), (145.0, 0.0)]
    per_axis = [500, 400, 300, 200, 100]
    normals = np.concatenate([noisy_axes([ax], n, 0.03, rng) for ax, n in zip(truth, per_axis)])
    axes, counts = spherical_axis_kmeans(normals, 5, np.random.default_rng(0))
    assert len(axes) == 5
    np.testing.assert_allclose(np.linalg.norm(axes, axis=1), 1.0)
    np.testing.assert_array_equal(counts, per_axis)       # sorted by support, exact members
    for (yaw, tilt), axis in zip(truth, axes):
        y, t = np.radians(yaw), np.radians(tilt)
        true = np.array([np.cos(t) * np.cos(y), np.cos(t) * np.sin(y), np.sin(t)])
        assert np.degrees(np.arccos(min(1.0, abs(axis @ true)))) < 1.0


def test_dominant_directions_picks_two_largest_horizontal_separated_axes():
    def h(deg):
        return [np.cos(np.radians(deg)), np.sin(np.radians(deg)), 0.0]

    axes = np.array([[0, 0, 1.0], h(30), h(35), h(80), h(120)])
    counts = np.array([100, 90, 80, 70, 60])
    dom = dominant_directions(axes, counts, max_tilt_deg=20, min_separation_deg=20)
    assert axis_angle_deg(yaw_deg(dom[0]), 30) < 1e-9
    assert axis_angle_deg(yaw_deg(dom[1]), 80) < 1e-9     # 35 deg is too close to dom1


def test_dominant_directions_fallbacks():
    # only one wall direction: dom2 is dom1 turned by 90 deg
    dom = dominant_directions(np.array([[np.cos(0.3), np.sin(0.3), 0.0]]), np.array([5]),
                              20, 20)
    np.testing.assert_allclose(dom @ dom.T, np.eye(2), atol=1e-12)
    # no wall direction at all: x and y
    dom = dominant_directions(np.array([[0.0, 0.0, 1.0]]), np.array([5]), 20, 20)
    np.testing.assert_array_equal(dom, [[1, 0, 0], [0, 1, 0]])


def test_tilted_axis_is_not_a_wall_direction():
    tilt = np.radians(30)
    axes = np.array([[np.cos(tilt), 0, np.sin(tilt)], [0, 1.0, 0.0]])
    dom = dominant_directions(axes, np.array([10, 5]), max_tilt_deg=20, min_separation_deg=20)
    np.testing.assert_allclose(abs(dom[0] @ [0, 1, 0]), 1.0)


def test_refine_axes_finds_the_walls_under_the_clutter_of_their_cluster():
    # walls at 30 deg; furniture normals spread over 30-70 deg join the same k-means cluster
    # and pull its centre several degrees off the walls; the mode stays on them
    rng = np.random.default_rng(3)
    walls = noisy_axes([(30.0, 0.0)], 6000, 0.01, rng)
    clutter = noisy_axes([(yaw, 0.0) for yaw in rng.uniform(30.0, 70.0, 40)], 60, 0.01, rng)
    other = noisy_axes([(120.0, 0.0)], 3000, 0.01, rng)
    normals = np.concatenate([walls, clutter, other])
    axes, counts = spherical_axis_kmeans(normals, 2, np.random.default_rng(0))
    assert axis_angle_deg(yaw_deg(axes[0]), 30.0) > 2.0        # the centre is pulled off
    modes, support = refine_axes(normals, axes, counts, cone_deg=5.0)
    assert axis_angle_deg(yaw_deg(modes[0]), 30.0) < 0.25      # the clutter inside the cone
    assert axis_angle_deg(yaw_deg(modes[1]), 120.0) < 0.1
    np.testing.assert_array_equal(support, counts)             # the clusters' own support


def test_refine_axes_keeps_a_mode_once():
    normals = noisy_axes([(10.0, 0.0)], 2000, 0.01, np.random.default_rng(0))
    start = np.array([[np.cos(np.radians(a)), np.sin(np.radians(a)), 0.0] for a in (8.0, 12.0)])
    modes, support = refine_axes(normals, start, np.array([1200, 800]), cone_deg=5.0)
    assert len(modes) == 1 and support[0] == 2000
    assert axis_angle_deg(yaw_deg(modes[0]), 10.0) < 0.1


def test_snap_yaw_rounds_to_the_step_and_folds_opposite_axes():
    for deg in (0.004, 33.337, -91.5049, 179.996, 359.9999):
        v = snap_yaw(np.array([np.cos(np.radians(deg)), np.sin(np.radians(deg)), 0.0]),
                     YAW_STEP_DEG)
        yaw = np.degrees(np.arctan2(v[1], v[0]))
        assert 0.0 <= yaw < 180.0
        assert abs(yaw / YAW_STEP_DEG - round(yaw / YAW_STEP_DEG)) < 1e-6
        assert axis_angle_deg(yaw, deg % 180.0) <= YAW_STEP_DEG / 2 + 1e-9
        opposite = snap_yaw(-np.array([np.cos(np.radians(deg)), np.sin(np.radians(deg)), 0.0]),
                            YAW_STEP_DEG)
        np.testing.assert_array_equal(opposite, v)


def test_directions_do_not_depend_on_point_order_float32_or_one_point():
    # the same surfaces must give the same dom1 and dom2, to the bit: the points shuffled,
    # saved as float32, or one of them dropped (each once changed the whole normal draw)
    points = cloud_with_walls([(23.0, 5.0), (113.0, 3.0), (70.0, 2.0)], seed=2) + [7.3, -4.1, 0.2]
    params = SegmentationParams(direction_max_samples=2000)     # the subsampling path too
    rng = np.random.default_rng(5)
    variants = [points, points[rng.permutation(len(points))],
                points.astype(np.float32).astype(np.float64), points[1:]]
    found = [estimate_dominant_directions(v, params, np.random.default_rng(0)) for v in variants]
    for dom in found[1:]:
        np.testing.assert_array_equal(dom, found[0])
    assert axis_angle_deg(yaw_deg(found[0][0]), 23.0) < 0.5


def test_too_few_points_give_the_x_and_y_axes():
    params = SegmentationParams()
    for points in (np.zeros((0, 3)), np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])):
        dom = estimate_dominant_directions(points, params, np.random.default_rng(0))
        np.testing.assert_array_equal(dom, [[1, 0, 0], [0, 1, 0]])


def _normals(shares, n=1000, seed=0):
    """Unit normals, ``shares`` (x, y, z) of them near each axis (within 10 deg).

    The rest point along (1, 1, 1), far from every axis.
    """
    rng = np.random.default_rng(seed)
    out = []
    for axis, share in enumerate(shares):
        v = np.zeros((int(share * n), 3))
        v[:, axis] = rng.choice([-1.0, 1.0], len(v))
        v += rng.normal(0.0, 0.05, v.shape)
        out.append(v)
    rest = n - sum(len(v) for v in out)
    out.append(np.tile([1.0, 1.0, 1.0], (rest, 1)) + rng.normal(0.0, 0.05, (rest, 3)))
    v = np.concatenate(out)
    return v / np.linalg.norm(v, axis=1, keepdims=True)


@pytest.mark.parametrize('shares, fragment', [
    ((0.2, 0.2, 0.5), None),                      # an indoor scan: floor and ceiling face up
    ((0.25, 0.29, 0.28), None),                   # its floor left out: the ceiling still does
    ((0.2, 0.5, 0.2), '--up y'),                  # a y-up cloud read as z-up
    ((0.5, 0.2, 0.2), 'rotate it z-up'),          # lying on its side along x
    ((0.4, 0.4, 0.03), '3 % of the normals'),     # walls alone
    ((0.05, 0.05, 0.08), 'no floor and no ceiling'),  # walls alone, facing neither x nor y
    ((0.05, 0.05, 0.2), None),                    # few walls facing x or y, a ceiling
])
def test_up_axis_warning(shares, fragment):
    message = up_axis_warning(_normals(shares))
    if fragment is None:
        assert message is None
    else:
        assert message.startswith(('the cloud may lie on its side', 'few surfaces face up'))
        assert fragment in message
    assert up_axis_warning(np.zeros((0, 3))) is None


def test_check_up_axis_on_a_room_and_on_its_side():
    # an 8 x 8 x 2.5 m room (floor, ceiling, four walls): upright no line; turned y-up, its
    # floor and ceiling face y (128 m2) and two walls face z (40 m2), and it warns
    rng = np.random.default_rng(3)
    walls = [wall_patches(yaw, offsets=(-4.0, 4.0), length=8.0, height=2.5, rng=rng)
             for yaw in (0.0, 90.0)]
    room = np.concatenate([floor_and_ceiling(-4.0, 4.0, rng), *walls])
    params = SegmentationParams()
    assert check_up_axis(room, params) is None
    sideways = check_up_axis(room[:, [0, 2, 1]], params)
    assert sideways is not None and sideways.startswith('the cloud may lie on its side')
    assert "up_axis 'y'" in sideways
    assert check_up_axis(np.zeros((0, 3)), params) is None


def test_largest_planes_by_hand():
    rng = np.random.default_rng(5)

    def at(n, normal, axis, offset):
        pos = rng.uniform(0.0, 8.0, (n, 3))
        pos[:, axis] = offset
        return np.tile(normal, (n, 1)), pos

    parts = [at(50, (0, 0, 1), 2, 0.0), at(30, (0, 0, -1), 2, 2.5),   # floor, ceiling
             at(40, (1, 0, 0), 0, 0.05), at(20, (-1, 0, 0), 0, 3.0),  # two walls facing x
             at(10, (0, 1, 0), 1, 1.0)]                               # one facing y
    normals = np.concatenate([n for n, _ in parts]).astype(float)
    positions = np.concatenate([p for _, p in parts])
    np.testing.assert_allclose(largest_planes(normals, positions), [40 / 150, 10 / 150, 50 / 150])
    # a floor tilted by 5 deg over 20 m spans 1.7 m of z, but it is one plane along its normal
    t = np.radians(5.0)
    n = np.array([0.0, -np.sin(t), np.cos(t)])
    uv = rng.uniform(0.0, 20.0, (100, 2))
    tilted = uv[:, :1] * [1.0, 0.0, 0.0] + uv[:, 1:] * [0.0, np.cos(t), np.sin(t)]
    assert largest_planes(np.tile(n, (100, 1)), tilted)[2] == 1.0
    assert largest_planes(np.tile(n, (100, 1)), tilted[:, [0, 1, 1]])[2] < 0.2   # along z only


def box_building(rng, size=(10.0, 4.0, 2.6), density=150.0):
    """Floor, ceiling and four outer walls of a box, sampled evenly, 5 mm noise."""
    w, d, h = size

    def sample(area, corner, du, dv):
        u = rng.random((int(area * density), 2))
        return np.asarray(corner) + u[:, :1] * np.asarray(du) + u[:, 1:] * np.asarray(dv)

    parts = [sample(w * d, (0, 0, z), (w, 0, 0), (0, d, 0)) for z in (0.0, h)]
    parts += [sample(w * h, (0, y, 0), (w, 0, 0), (0, 0, h)) for y in (0.0, d)]
    parts += [sample(d * h, (x, 0, 0), (0, d, 0), (0, 0, h)) for x in (0.0, w)]
    points = np.concatenate(parts)
    return points + rng.normal(0.0, 0.005, points.shape)


def test_small_building_on_its_side_is_told_by_its_largest_plane():
    # 10 x 4 x 2.6 m: upright, floor and ceiling (40 m2 each) beat the long walls (26 m2); on
    # its side, only the plane cue warns (the share of normals along z stays above 0.6 of y's)
    points = box_building(np.random.default_rng(7))
    params = SegmentationParams()
    assert check_up_axis(points, params) is None
    sideways = np.column_stack([points[:, 0], points[:, 2], -points[:, 1]])
    message = check_up_axis(sideways, params)
    assert message is not None and 'largest plane facing z' in message and '--up y' in message
    normals = estimate_normals(sideways, params.normal_radius, params.normal_max_nn,
                               params.direction_max_samples)
    assert up_axis_warning(normals) is None      # the share cue alone is silent


def test_walls_alone_facing_neither_x_nor_y_are_warned():
    # the box's walls only (floor and ceiling left out) and a 2 x 1 m table top, turned 45 deg
    # about z: both ratios stay high (hardly a normal within 20 deg of x or y; the table is
    # the largest plane), but only about 3 % of the normals face up
    rng = np.random.default_rng(8)
    points = box_building(rng)
    table = np.column_stack([rng.uniform(3.0, 5.0, 300), rng.uniform(1.0, 2.0, 300),
                             np.full(300, 0.75)])
    walls = np.concatenate([points[(points[:, 2] > 0.1) & (points[:, 2] < 2.5)], table])
    c, s = np.cos(np.radians(45.0)), np.sin(np.radians(45.0))
    turned = walls @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]).T
    message = check_up_axis(turned, SegmentationParams())
    assert message is not None and message.startswith('few surfaces face up')
    assert 'no floor and no ceiling' in message
    assert check_up_axis(points, SegmentationParams()) is None


def _band_of_walls(rng, lx=30.0, ly=20.0, n=200_000):
    """Points on the four walls of an lx x ly building and a dividing wall, 0.1-2.0 m up."""
    ends = np.array([[(0, 0), (lx, 0)], [(lx, 0), (lx, ly)], [(lx, ly), (0, ly)],
                     [(0, ly), (0, 0)], [(lx / 2, 0), (lx / 2, ly)]], dtype=np.float64)
    length = np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1)
    k = rng.choice(len(ends), n, p=length / length.sum())
    xy = ends[k, 0] + (ends[k, 1] - ends[k, 0]) * rng.random(n)[:, None]
    return np.column_stack([xy, rng.uniform(0.1, 2.0, n)])


def _noisy_band_of_walls():
    """(band, band with 5 % uniform random points in its bounding box), seeded."""
    rng = np.random.default_rng(0)
    band = _band_of_walls(rng)
    lo, hi = band.min(axis=0), band.max(axis=0)
    return band, np.vstack([band, lo + rng.random((len(band) // 20, 3)) * (hi - lo)])


def test_the_up_share_reads_the_normals_on_sampled_surfaces_only():
    # a band of walls with 5 % uniform random points in its box: a noise point has too few
    # neighbours for a plane, and its normal (open3d's default when the fit fails: z) lifts
    # the share of normals facing up. directions_and_up_share reads only the normals in busy
    # voxels left after the noise filter (pipeline.voxelize), as the walls-alone gate needs
    from functools import partial

    from room_segmentation.core import pipeline, voxel_grid
    from room_segmentation.core.directions import (
        UP_MIN_SHARE,
        directions_and_up_share,
        up_axis_shares,
    )

    band, cloud = _noisy_band_of_walls()
    params = SegmentationParams()
    pts, _, grid, _, occupied = pipeline.voxelize(cloud, params)
    on_surface = partial(voxel_grid.occupied_at, grid, occupied)
    dom, share = directions_and_up_share(pts, params, np.random.default_rng(1),
                                         on_surface=on_surface)
    dom_all, share_all = directions_and_up_share(pts, params, np.random.default_rng(1))
    normals = estimate_normals(pts, params.normal_radius, params.normal_max_nn,
                               params.direction_max_samples)
    assert share_all == pytest.approx(up_axis_shares(normals)[2])
    assert share < 0.02 < share_all - 0.03          # the clean band has no normal facing up
    assert share < UP_MIN_SHARE
    np.testing.assert_array_equal(dom, dom_all)     # dom1 and dom2 read every normal
    for d in dom:                                    # along the walls, x and y
        assert min(axis_angle_deg(yaw_deg(d), 0.0), axis_angle_deg(yaw_deg(d), 90.0)) < 2.0
    # a clean cloud loses no normal to the filter
    pts, _, grid, _, occupied = pipeline.voxelize(band, params)
    _, clean = directions_and_up_share(pts, params, np.random.default_rng(1),
                                       on_surface=partial(voxel_grid.occupied_at, grid, occupied))
    assert clean < UP_MIN_SHARE
    _, clean_all = directions_and_up_share(pts, params, np.random.default_rng(1))
    assert clean == pytest.approx(clean_all)


def test_a_refused_clouds_hint_reads_the_normals_the_pipeline_warns_on():
    # check_up_axis (the hint the node adds to a refused cloud) and the pipeline's warning
    # read the same normals: those on sampled surfaces. Over every normal, the 5 % of noise
    # points would give other shares (7 % facing z against 0 %)
    from functools import partial

    from room_segmentation.core import pipeline, voxel_grid
    from room_segmentation.core.directions import directions_and_up_share

    _, cloud = _noisy_band_of_walls()
    params = SegmentationParams()
    pts, _, grid, _, occupied = pipeline.voxelize(cloud, params)
    warned = []
    directions_and_up_share(pts, params, np.random.default_rng(1), warn=warned.append,
                            on_surface=partial(voxel_grid.occupied_at, grid, occupied))
    assert len(warned) == 1 and check_up_axis(cloud, params) == warned[0]
    everything = up_axis_warning(*estimate_normals(
        pts, params.normal_radius, params.normal_max_nn, params.direction_max_samples,
        with_positions=True))
    assert everything is not None and everything != warned[0]
    assert ' 0 % of the normals lie within 20 deg of z' in warned[0]
    # a grid over max_voxels: every normal is read, and the hint still comes
    assert check_up_axis(cloud, SegmentationParams(max_voxels=1000)) == everything
    assert check_up_axis(np.full((10, 3), np.nan), params) is None


def test_occupied_at_reads_the_voxel_of_each_point():
    from room_segmentation.core.voxel_grid import VoxelGrid, occupied_at

    grid = VoxelGrid(np.array([1.0, -2.0, 0.5]), 0.5, (4, 3, 2))
    occupied = np.zeros(grid.shape, dtype=bool)
    occupied[2, 1, 1] = True
    points = np.array([[2.1, -1.4, 1.2], [2.4, -1.1, 1.4], [1.1, -1.9, 0.6], [2.1, -1.4, 0.9]])
    np.testing.assert_array_equal(occupied_at(grid, occupied, points), [True, True, False, False])
