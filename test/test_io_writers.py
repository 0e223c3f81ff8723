"""Writers: labelled PLY and labels NPY round-trip exactly and write atomically."""

import os

import numpy as np
import open3d as o3d
import pytest

from room_segmentation.io import read_points, write_labelled_ply, write_labels_npy, write_ply
from room_segmentation.io.axes import box_from_z_up, from_z_up, to_z_up
from room_segmentation.render.palette import room_colours

PLY_ROW = np.dtype([('x', '<f4'), ('y', '<f4'), ('z', '<f4'), ('room_id', '<i4'),
                    ('red', 'u1'), ('green', 'u1'), ('blue', 'u1')])


@pytest.fixture
def labelled():
    rng = np.random.default_rng(3)
    points = rng.uniform(-20, 20, size=(1000, 3)).astype(np.float32).astype(np.float64)
    labels = rng.integers(-1, 7, size=1000).astype(np.int32)
    return points, labels


def _body(path, n):
    data = path.read_bytes()
    head, body = data.split(b'end_header\n', 1)
    assert len(body) == n * PLY_ROW.itemsize
    return head.decode(), np.frombuffer(body, dtype=PLY_ROW)


def test_labelled_ply_layout_and_values(tmp_path, labelled):
    points, labels = labelled
    write_labelled_ply(tmp_path / 'r.ply', points, labels)
    head, rows = _body(tmp_path / 'r.ply', len(points))
    assert 'format binary_little_endian 1.0' in head and 'element vertex 1000' in head
    for prop in ('float x', 'float y', 'float z', 'int room_id', 'uchar red', 'uchar green',
                 'uchar blue'):
        assert f'property {prop}\n' in head
    np.testing.assert_array_equal(np.column_stack([rows['x'], rows['y'], rows['z']]), points)
    np.testing.assert_array_equal(rows['room_id'], labels)
    rgb = np.column_stack([rows['red'], rows['green'], rows['blue']])
    np.testing.assert_array_equal(rgb, room_colours(labels))
    assert (rgb[labels == -1] == 128).all()


def test_labelled_ply_reads_back_with_own_reader_and_open3d(tmp_path, labelled):
    points, labels = labelled
    write_labelled_ply(tmp_path / 'r.ply', points, labels)
    np.testing.assert_array_equal(read_points(tmp_path / 'r.ply'), points)
    cloud = o3d.io.read_point_cloud(str(tmp_path / 'r.ply'))
    np.testing.assert_array_equal(np.asarray(cloud.points), points)
    np.testing.assert_allclose(np.asarray(cloud.colors) * 255, room_colours(labels), atol=1e-6)


def test_georeferenced_coordinates_are_written_as_double(tmp_path, labelled):
    points, labels = labelled
    utm = points + [512_345.678, 5_412_345.678, 312.5]        # float32 would round to 0.5 m
    write_labelled_ply(tmp_path / 'r.ply', utm, labels)
    head = (tmp_path / 'r.ply').read_bytes().split(b'end_header\n', 1)[0].decode()
    assert 'property double x\n' in head and 'property int room_id\n' in head
    np.testing.assert_array_equal(read_points(tmp_path / 'r.ply'), utm)
    cloud = o3d.io.read_point_cloud(str(tmp_path / 'r.ply'))
    np.testing.assert_array_equal(np.asarray(cloud.points), utm)
    write_ply(tmp_path / 'p.ply', utm)
    np.testing.assert_array_equal(read_points(tmp_path / 'p.ply'), utm)
    write_ply(tmp_path / 'small.ply', points)                  # a local frame stays float32
    assert b'property float x' in (tmp_path / 'small.ply').read_bytes()[:300]


def test_labels_npy_is_int32(tmp_path, labelled):
    _, labels = labelled
    write_labels_npy(tmp_path / 'l.npy', labels.astype(np.int64))
    back = np.load(tmp_path / 'l.npy')
    assert back.dtype == np.int32
    np.testing.assert_array_equal(back, labels)


def test_bad_arguments_write_nothing(tmp_path, labelled):
    points, labels = labelled
    with pytest.raises(ValueError, match=r'labels must have shape \(1000,\)'):
        write_labelled_ply(tmp_path / 'r.ply', points, labels[:-1])
    with pytest.raises(ValueError, match='labels must be integers'):
        write_labelled_ply(tmp_path / 'r.ply', points, labels.astype(float))
    with pytest.raises(ValueError, match=r'points must have shape \(N, 3\)'):
        write_labelled_ply(tmp_path / 'r.ply', points[:, :2], labels)
    with pytest.raises(ValueError, match='labels must have shape'):
        write_labels_npy(tmp_path / 'l.npy', labels.reshape(10, 100))
    assert os.listdir(tmp_path) == []


def test_failed_write_leaves_old_file_and_no_temporary(tmp_path, labelled):
    points, labels = labelled
    target = tmp_path / 'l.npy'
    target.write_bytes(b'old')
    with pytest.raises(ValueError):
        write_labels_npy(target, np.array(['a', 'b']))
    assert target.read_bytes() == b'old' and os.listdir(tmp_path) == ['l.npy']
    with pytest.raises(FileNotFoundError):
        write_labelled_ply(tmp_path / 'missing' / 'r.ply', points, labels)
    assert os.listdir(tmp_path) == ['l.npy']


def test_overwrite_is_atomic_replace(tmp_path, labelled):
    points, labels = labelled
    target = tmp_path / 'r.ply'
    target.write_bytes(b'old')
    write_labelled_ply(target, points, labels)
    assert os.listdir(tmp_path) == ['r.ply']
    np.testing.assert_array_equal(read_points(target), points)
    mask = os.umask(0)
    os.umask(mask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~mask  # not mkstemp's private 0o600


def test_y_up_rotation_is_proper_and_invertible():
    rng = np.random.default_rng(0)
    points = rng.normal(size=(50, 3))
    rotated = to_z_up(points, 'y')
    np.testing.assert_array_equal(rotated[:, 2], points[:, 1])  # input y is the new up
    np.testing.assert_array_equal(from_z_up(rotated, 'y'), points)
    matrix = to_z_up(np.eye(3), 'y').T
    assert np.linalg.det(matrix) == pytest.approx(1.0)
    np.testing.assert_array_equal(to_z_up(points, 'z'), points)
    low, high = box_from_z_up(rotated.min(0), rotated.max(0), 'y')
    np.testing.assert_allclose(low, points.min(0))
    np.testing.assert_allclose(high, points.max(0))
    with pytest.raises(ValueError, match='up axis must be one of z, y'):
        to_z_up(points, 'x')
