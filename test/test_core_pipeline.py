"""segment_rooms end to end on a hand-built two-room cloud, and its input errors."""

import os
from pathlib import Path
import subprocess
import sys

from core_fixtures import two_room_cloud
import numpy as np
import pytest
from scipy import ndimage

from room_segmentation.core import SegmentationError, SegmentationParams, segment_rooms

PERSISTENCE = SegmentationParams(clustering='persistence')


@pytest.fixture(scope='module')
def two_rooms():
    points, room = two_room_cloud(seed=0)
    return points, room, segment_rooms(points, PERSISTENCE)


def one_line_error(points, params=None, match=None):
    with pytest.raises(SegmentationError, match=match) as info:
        segment_rooms(points, params)
    message = str(info.value)
    assert message and '\n' not in message
    return message


def test_empty_cloud():
    assert 'empty' in one_line_error(np.zeros((0, 3)))


def test_all_nan_cloud():
    assert 'no finite points' in one_line_error(np.full((500, 3), np.nan))


def test_too_few_points():
    rng = np.random.default_rng(0)
    message = one_line_error(rng.uniform(0, 5, (99, 3)))
    assert '99 finite points' in message and 'min_points=100' in message


def test_too_few_finite_points_among_nan():
    pts = np.random.default_rng(1).uniform(0, 5, (300, 3))
    pts[50:] = np.nan
    assert '50 finite points' in one_line_error(pts)


def test_flat_cloud():
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(0, 10, 5000), rng.uniform(0, 10, 5000),
                           np.zeros(5000)])
    assert 'flat' in one_line_error(pts)


@pytest.mark.parametrize('bad', [np.zeros((200, 2)), np.zeros(300),
                                 np.array([['1', '2', '3']] * 200)])
def test_wrong_shape_or_dtype(bad):
    assert 'points must be' in one_line_error(bad)


def test_far_outliers_are_left_unlabelled():
    points, _ = two_room_cloud(seed=0, step=0.2)
    clean = segment_rooms(points, PERSISTENCE)
    rng = np.random.default_rng(2)
    strays = np.vstack([[[3000.0, 3000.0, 3000.0]], rng.uniform(-300, 300, (20, 3)) + 500])
    seg = segment_rooms(np.vstack([points, strays]), PERSISTENCE)
    assert (seg.labels[len(points):] == -1).all()
    np.testing.assert_array_equal(seg.labels[:len(points)], clean.labels)


def test_grid_too_large():
    points, _ = two_room_cloud(seed=0, step=0.2)
    message = one_line_error(points, SegmentationParams(max_voxels=1000))
    assert 'max_voxels=1000' in message and 'voxel_size' in message


@pytest.mark.parametrize('unit', [100.0, 1000.0])
def test_cloud_in_centimetres_or_millimetres(unit):
    points, _ = two_room_cloud(seed=0, step=0.2)
    message = one_line_error(points * unit)
    assert 'max_voxels' in message and 'centimetres or millimetres?' in message
    # a cloud in metres that is merely too large for max_voxels gets no such hint
    message = one_line_error(points, SegmentationParams(max_voxels=1000))
    assert 'max_voxels' in message and 'metres?' not in message


def test_no_enclosed_volume():
    # a single vertical facade: nothing is enclosed
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(0, 6, 20000), np.zeros(20000) + rng.normal(0, .01, 20000),
                           rng.uniform(0, 3, 20000)])
    pts = np.vstack([pts, [[0, 2.0, 0], [6, 2.0, 3]]])   # span 3 voxels along y
    assert 'no interior' in one_line_error(pts)


def test_bad_params_are_a_value_error_before_any_work():
    with pytest.raises(ValueError, match='voxel_size'):
        segment_rooms(np.zeros((0, 3)), SegmentationParams(voxel_size=-1.0))


def test_result_contract(two_rooms):
    points, _, seg = two_rooms
    nx, ny, nz = seg.grid.shape
    assert seg.labels.shape == (len(points),) and seg.labels.dtype == np.int32
    assert seg.pf_map.shape == (nx, ny) and seg.pf_map.dtype == np.float32
    assert seg.room_map.shape == (nx, ny) and seg.room_map.dtype == np.int32
    assert seg.interior_mask.shape == seg.busy.shape == seg.potential_field.shape == (nx, ny, nz)
    np.testing.assert_array_equal(np.isnan(seg.pf_map), ~seg.interior_mask.any(axis=2))
    interior = seg.interior_mask.any(axis=2)
    assert not (seg.room_map >= 0)[~interior].any()
    # interior cells left out of every room are specks smaller than min_room_area
    specks, n = ndimage.label(interior & (seg.room_map < 0), structure=np.ones((3, 3)))
    sizes = np.bincount(specks.ravel())[1:] * seg.grid.voxel_size ** 2
    assert (sizes < seg.params.min_room_area).all()
    assert (interior & (seg.room_map < 0)).sum() <= 0.01 * interior.sum()
    assert [r.room_id for r in seg.rooms] == list(range(seg.n_rooms))
    for room in seg.rooms:
        mine = points[seg.labels == room.room_id]
        assert room.point_count == len(mine)
        np.testing.assert_allclose(room.centroid, mine.mean(axis=0), rtol=0, atol=1e-9)
        np.testing.assert_array_equal(room.bbox_min, mine.min(axis=0))
        np.testing.assert_array_equal(room.bbox_max, mine.max(axis=0))
        assert room.area_m2 == pytest.approx((seg.room_map == room.room_id).sum()
                                             * seg.grid.voxel_size ** 2)
    names = [s.name for s in seg.stages]
    assert names == ['voxelization', 'vertical_morphology', 'dominant_directions', 'interior',
                     'potential_field', 'visibility', 'clustering', 'labeling', 'room_facts']
    np.testing.assert_allclose(np.abs(seg.dominant_directions @ [1.0, 0.0, 0.0]).max(), 1.0,
                               atol=0.01)


def test_two_rooms_are_found_and_points_follow_them(two_rooms):
    points, room, seg = two_rooms
    assert seg.n_rooms == 2
    for r in (0, 1):
        lab = seg.labels[room == r]
        values, counts = np.unique(lab[lab >= 0], return_counts=True)
        assert counts.max() >= 0.97 * len(lab), (r, values, counts)
    major = [np.bincount(seg.labels[room == r][seg.labels[room == r] >= 0]).argmax()
             for r in (0, 1)]
    assert major[0] != major[1]
    # room_at on the two room centres
    np.testing.assert_array_equal(seg.room_at(np.array([[2.0, 1.5], [6.0, 1.5]])), major)
    assert seg.room_at(np.array([[-5.0, 0.0]]))[0] == -1


def test_room_map_within_matches_a_brute_force_nearest_room(two_rooms):
    _, _, seg = two_rooms
    s = seg.grid.voxel_size
    rooms = np.argwhere(seg.room_map >= 0)
    for reach in (0.0, s, 2.5 * s):
        got = seg.room_map_within(reach)
        np.testing.assert_array_equal(got[seg.room_map >= 0], seg.room_map[seg.room_map >= 0])
        for i, j in np.argwhere(seg.room_map < 0):
            d = np.hypot(*(rooms - [i, j]).T) * s
            if d.min() > reach + 1e-9:
                assert got[i, j] == -1
            else:                                   # the room of a nearest room cell
                nearest = rooms[np.isclose(d, d.min())]
                assert got[i, j] in set(seg.room_map[nearest[:, 0], nearest[:, 1]].tolist())
    # a query on a cell next to a room, with and without the tolerance
    i, j = np.argwhere((seg.room_map_within(s) >= 0) & (seg.room_map < 0))[0]
    xy = seg.grid.cell_centres_xy(np.array([[i, j]]))
    assert seg.room_at(xy)[0] == -1
    assert seg.room_at(xy, max_distance=s)[0] == seg.room_map_within(s)[i, j] >= 0


def test_non_finite_points_get_minus_one_and_change_nothing_else(two_rooms):
    points, _, seg = two_rooms
    rng = np.random.default_rng(3)
    n_bad = 500
    bad = np.full((n_bad, 3), np.nan)
    bad[::3, 0] = np.inf
    bad[1::3] = [1.0, -np.inf, 2.0]
    at = np.sort(rng.choice(len(points) + n_bad, n_bad, replace=False))
    mixed = np.empty((len(points) + n_bad, 3))
    is_bad = np.zeros(len(mixed), dtype=bool)
    is_bad[at] = True
    mixed[is_bad], mixed[~is_bad] = bad, points
    seg2 = segment_rooms(mixed, PERSISTENCE)
    assert (seg2.labels[is_bad] == -1).all()
    np.testing.assert_array_equal(seg2.labels[~is_bad], seg.labels)
    np.testing.assert_array_equal(seg2.room_map, seg.room_map)


def test_same_seed_same_result(two_rooms):
    points, _, seg = two_rooms
    again = segment_rooms(points, PERSISTENCE)
    np.testing.assert_array_equal(again.labels, seg.labels)


_LABELS_DIGEST = """
import hashlib
from core_fixtures import two_room_cloud
from room_segmentation.core import SegmentationParams, segment_rooms
points, _ = two_room_cloud(seed=0)
for clustering in ('persistence', 'paper'):
    seg = segment_rooms(points, SegmentationParams(clustering=clustering))
    print(clustering, seg.n_rooms, hashlib.sha256(seg.labels.tobytes()).hexdigest())
"""


def test_labels_do_not_depend_on_the_number_of_threads():
    """open3d's normals run on every core: one thread or two must give the same labels."""
    here = Path(__file__).parent
    outputs = []
    for threads in ('1', '2'):
        path = [str(here), *filter(None, [os.environ.get('PYTHONPATH')])]
        env = dict(os.environ, OMP_NUM_THREADS=threads, PYTHONPATH=os.pathsep.join(path))
        result = subprocess.run([sys.executable, '-c', _LABELS_DIGEST], env=env, cwd=here,
                                capture_output=True, text=True, timeout=300)
        assert result.returncode == 0, result.stderr[-2000:]
        outputs.append(result.stdout.split())
    assert outputs[0] == outputs[1]
    assert outputs[0][1] == '2' and outputs[0][4] != '0'   # the rooms were found at all


def test_labels_do_not_depend_on_the_order_of_the_points():
    """A map exported in another point order is the same map: the same room for every point.

    The building is turned (the digital rays of Eq. (1) then step with the yaw of dom1) and
    the normals are subsampled, the path whose draw once followed the order of the points.
    """
    points, _ = two_room_cloud(seed=2)
    a = np.radians(27.0)
    points = points @ np.array([[np.cos(a), np.sin(a), 0], [-np.sin(a), np.cos(a), 0],
                                [0, 0, 1.0]])
    params = SegmentationParams(clustering='persistence', direction_max_samples=300)
    perm = np.random.default_rng(0).permutation(len(points))
    first = segment_rooms(points, params)
    again = segment_rooms(points[perm], params)
    assert first.n_rooms == 2
    np.testing.assert_array_equal(again.dominant_directions, first.dominant_directions)
    np.testing.assert_array_equal(again.labels, first.labels[perm])


def test_progress_gets_one_line_per_stage():
    points, _ = two_room_cloud(seed=1, step=0.08)
    lines = []
    segment_rooms(points, PERSISTENCE, progress=lines.append)
    assert len(lines) == 9 and all('\n' not in line for line in lines)
    assert lines[0].startswith('voxelization: ')


def test_two_rooms_paper_clustering():
    points, room = two_room_cloud(seed=0)
    seg = segment_rooms(points, SegmentationParams(clustering='paper'))
    assert seg.n_rooms == 2
    for r in (0, 1):
        lab = seg.labels[room == r]
        assert np.bincount(lab[lab >= 0]).max() >= 0.97 * len(lab)


def test_rotated_building_dominant_directions_and_rooms():
    points, room = two_room_cloud(seed=2)
    t = np.radians(23.0)
    rot = np.array([[np.cos(t), -np.sin(t), 0.0], [np.sin(t), np.cos(t), 0.0], [0, 0, 1.0]])
    seg = segment_rooms(points @ rot.T, PERSISTENCE)
    yaws = np.degrees(np.arctan2(seg.dominant_directions[:, 1],
                                 seg.dominant_directions[:, 0])) % 180.0
    for want in (23.0, 113.0):
        assert (np.minimum(abs(yaws - want), 180 - abs(yaws - want)) < 3.0).any(), yaws
    assert seg.n_rooms == 2
    for r in (0, 1):
        lab = seg.labels[room == r]
        assert np.bincount(lab[lab >= 0]).max() >= 0.97 * len(lab)
