"""Point-cloud readers: every format round-trips exactly; malformed files fail with one line."""

from pathlib import Path

import laspy
import numpy as np
import open3d as o3d
import pytest

from room_segmentation.io import PointCloudFormatError, read_points, write_ply

RNG_SEED = 7


@pytest.fixture
def cloud() -> np.ndarray:
    """(200, 3) float32-representable points [m] in a 10 m box, seeded."""
    rng = np.random.default_rng(RNG_SEED)
    return rng.uniform(-5.0, 5.0, size=(200, 3)).astype(np.float32).astype(np.float64)


# --- helpers that write files independently of the code under test -----------------------------

def _ply_by_hand(path: Path, fmt: str, vertex: np.ndarray, types: dict[str, str],
                 before: str = '', after: str = '', tail: bytes = b'') -> Path:
    """Write a PLY with vertex rows ``vertex`` (structured) and PLY type names ``types``."""
    header = ['ply', f'format {fmt} 1.0', 'comment written by the test']
    header += [before] if before else []
    header.append(f'element vertex {len(vertex)}')
    header += [f'property {types[name]} {name}' for name in vertex.dtype.names]
    header += [after] if after else []
    header.append('end_header')
    with open(path, 'wb') as out:
        out.write(('\n'.join(header) + '\n').encode())
        if fmt == 'ascii':
            for row in vertex:
                out.write((' '.join(repr(v.item()) for v in row) + '\n').encode())
        else:
            order = '<' if fmt == 'binary_little_endian' else '>'
            out.write(vertex.astype(vertex.dtype.newbyteorder(order)).tobytes())
        out.write(tail)
    return path


def _vertex_rows(points: np.ndarray, coord: str = 'f4') -> np.ndarray:
    rows = np.zeros(len(points), dtype=[('nx', 'f4'), ('x', coord), ('y', coord), ('z', coord),
                                        ('red', 'u1'), ('intensity', 'u2')])
    rows['x'], rows['y'], rows['z'] = points.T
    rows['nx'] = 0.5
    rows['red'] = 200
    rows['intensity'] = 999
    return rows


def _open3d_points(path: Path) -> np.ndarray:
    """What open3d itself reads back (its ascii writers round to 6 significant digits)."""
    return np.asarray(o3d.io.read_point_cloud(str(path)).points)


PLY_TYPES = {'nx': 'float', 'x': 'float', 'y': 'float', 'z': 'float', 'red': 'uchar',
             'intensity': 'ushort'}


# --- PLY ----------------------------------------------------------------------------------------

@pytest.mark.parametrize('fmt', ['ascii', 'binary_little_endian', 'binary_big_endian'])
def test_ply_round_trip_every_format_with_extra_properties(tmp_path, cloud, fmt):
    path = _ply_by_hand(tmp_path / 'c.ply', fmt, _vertex_rows(cloud), PLY_TYPES)
    points = read_points(path)
    assert points.dtype == np.float64 and points.shape == (200, 3)
    np.testing.assert_array_equal(points, cloud)


@pytest.mark.parametrize('code,name', [('f8', 'double'), ('i2', 'short'), ('u1', 'uchar'),
                                       ('i4', 'int'), ('u4', 'uint32')])
def test_ply_big_endian_any_numeric_coordinate_type(tmp_path, code, name):
    values = np.arange(60, dtype=np.float64).reshape(20, 3) * 3
    if code.startswith('f'):
        values = values / 7.0
    rows = _vertex_rows(values, coord=code)
    types = dict(PLY_TYPES, x=name, y=name, z=name)
    path = _ply_by_hand(tmp_path / 'c.ply', 'binary_big_endian', rows, types)
    np.testing.assert_array_equal(read_points(path), values.astype(code).astype(np.float64))


@pytest.mark.parametrize('fmt', ['ascii', 'binary_little_endian'])
def test_ply_with_faces_after_and_an_element_before_vertices(tmp_path, cloud, fmt):
    camera = 'element camera 1\nproperty float view_px'
    faces = 'element face 1\nproperty list uchar int vertex_indices'
    rows = _vertex_rows(cloud)
    if fmt == 'ascii':
        path = tmp_path / 'c.ply'
        _ply_by_hand(path, fmt, rows, PLY_TYPES, after=faces, tail=b'3 0 1 2\n')
        text = path.read_bytes().replace(b'end_header\n', b'end_header\n')
        # put the camera element before the vertices: header line and one data line
        head, body = text.split(b'end_header\n')
        head = head.replace(b'element vertex', camera.encode() + b'\nelement vertex')
        path.write_bytes(head + b'end_header\n1.5\n' + body)
    else:
        path = tmp_path / 'c.ply'
        _ply_by_hand(path, fmt, rows, PLY_TYPES, after=faces,
                     tail=np.array([3], 'u1').tobytes() + np.array([0, 1, 2], '<i4').tobytes())
        head, body = path.read_bytes().split(b'end_header\n')
        head = head.replace(b'element vertex', camera.encode() + b'\nelement vertex')
        path.write_bytes(head + b'end_header\n' + np.array([1.5], '<f4').tobytes() + body)
    np.testing.assert_array_equal(read_points(path), cloud)


def test_ply_written_by_open3d_reads_back(tmp_path, cloud):
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cloud))
    for ascii_ in (False, True):
        path = tmp_path / f'o3d_{ascii_}.ply'
        assert o3d.io.write_point_cloud(str(path), pc, write_ascii=ascii_)
        np.testing.assert_array_equal(read_points(path), _open3d_points(path))
        np.testing.assert_allclose(read_points(path), cloud, rtol=0, atol=1e-5)


def test_ply_own_writer_round_trip_double(tmp_path):
    points = np.random.default_rng(RNG_SEED).normal(size=(500, 3)) * 100
    write_ply(tmp_path / 'd.ply', points, double=True)
    np.testing.assert_array_equal(read_points(tmp_path / 'd.ply'), points)


def test_ply_crlf_header(tmp_path, cloud):
    path = _ply_by_hand(tmp_path / 'c.ply', 'ascii', _vertex_rows(cloud), PLY_TYPES)
    path.write_bytes(path.read_bytes().replace(b'\n', b'\r\n'))
    np.testing.assert_array_equal(read_points(path), cloud)


# --- PCD ----------------------------------------------------------------------------------------

def _pcd_by_hand(path: Path, data: str, points: np.ndarray) -> Path:
    """PCD with fields x y z rgb and a 2-element field, in ``data`` ascii or binary."""
    n = len(points)
    header = ('# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n'
              'FIELDS intensity x y z rgb pair\nSIZE 2 4 4 8 4 4\nTYPE U F F F U F\n'
              f'COUNT 1 1 1 1 1 2\nWIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n'
              f'POINTS {n}\nDATA {data}\n')
    rows = np.zeros(n, dtype=[('intensity', '<u2'), ('x', '<f4'), ('y', '<f4'), ('z', '<f8'),
                              ('rgb', '<u4'), ('pair', '<f4', (2,))])
    rows['x'], rows['y'], rows['z'] = points.T
    rows['rgb'] = 0xFF8000
    rows['pair'] = [1.0, 2.0]
    with open(path, 'wb') as out:
        out.write(header.encode())
        if data == 'binary':
            out.write(rows.tobytes())
        else:
            for r in rows:
                x, y, z = (r[axis].item() for axis in 'xyz')
                out.write(f'{r["intensity"]} {x!r} {y!r} {z!r} {r["rgb"]} 1 2\n'.encode())
    return path


@pytest.mark.parametrize('data', ['ascii', 'binary'])
def test_pcd_round_trip_with_other_fields(tmp_path, cloud, data):
    path = _pcd_by_hand(tmp_path / 'c.pcd', data, cloud)
    np.testing.assert_array_equal(read_points(path), cloud)


@pytest.mark.parametrize('mode', [dict(write_ascii=True), dict(compressed=False),
                                  dict(compressed=True)])
def test_pcd_written_by_open3d_including_binary_compressed(tmp_path, cloud, mode):
    path = tmp_path / 'o3d.pcd'
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cloud))
    assert o3d.io.write_point_cloud(str(path), pc, **mode)
    if mode.get('compressed'):
        assert b'DATA binary_compressed' in path.read_bytes()[:400]
    np.testing.assert_array_equal(read_points(path), _open3d_points(path))
    np.testing.assert_allclose(read_points(path), cloud, rtol=0, atol=1e-5)


def test_pcd_keeps_nan_points_of_organised_clouds(tmp_path, cloud):
    cloud = cloud.copy()
    cloud[3] = np.nan
    points = read_points(_pcd_by_hand(tmp_path / 'c.pcd', 'binary', cloud))
    assert np.isnan(points[3]).all()
    np.testing.assert_array_equal(np.delete(points, 3, 0), np.delete(cloud, 3, 0))


# --- text ---------------------------------------------------------------------------------------

@pytest.mark.parametrize('suffix,sep,header', [
    ('.xyz', ' ', None), ('.txt', '\t', None), ('.csv', ',', 'x,y,z,intensity'),
    ('.csv', ';', 'X;Y;Z;i'), ('.txt', '  ', '// x y z i'), ('.pts', ' ', '200')])
def test_text_formats_round_trip(tmp_path, cloud, suffix, sep, header):
    lines = ['# a comment line', ''] + ([header] if header else [])
    lines += [sep.join(repr(v) for v in row) + f'{sep}42' for row in cloud.tolist()]
    lines.insert(len(lines) // 2, '# a comment in the middle')
    path = tmp_path / f'c{suffix}'
    path.write_text('\n'.join(lines) + '\n')
    np.testing.assert_array_equal(read_points(path), cloud)


def test_text_written_by_numpy_savetxt(tmp_path, cloud):
    np.savetxt(tmp_path / 'c.xyz', cloud, fmt='%.17g')
    np.testing.assert_array_equal(read_points(tmp_path / 'c.xyz'), cloud)


# --- NPY ----------------------------------------------------------------------------------------

@pytest.mark.parametrize('columns,dtype', [(3, np.float64), (3, np.float32), (6, np.float64),
                                           (4, np.int16)])
def test_npy_round_trip(tmp_path, cloud, columns, dtype):
    array = np.column_stack([cloud, np.ones((len(cloud), columns - 3))]).astype(dtype)
    np.save(tmp_path / 'c.npy', array)
    np.testing.assert_array_equal(read_points(tmp_path / 'c.npy'),
                                  array[:, :3].astype(np.float64))


def test_npy_structured_xyz(tmp_path, cloud):
    rows = np.zeros(len(cloud), dtype=[('i', 'u1'), ('x', 'f8'), ('y', 'f8'), ('z', 'f8')])
    rows['x'], rows['y'], rows['z'] = cloud.T
    np.save(tmp_path / 's.npy', rows)
    np.testing.assert_array_equal(read_points(tmp_path / 's.npy'), cloud)


# --- LAS / LAZ ----------------------------------------------------------------------------------

@pytest.mark.parametrize('suffix', ['.las', '.laz'])
def test_las_laz_scaled_round_trip(tmp_path, cloud, suffix):
    header = laspy.LasHeader(point_format=3, version='1.2')
    header.scales = np.array([2.0 ** -10] * 3)
    header.offsets = np.array([100.0, -200.0, 3.0])
    las = laspy.LasData(header)
    exact = np.round(cloud * 2 ** 10) / 2 ** 10 + header.offsets
    las.x, las.y, las.z = exact.T
    las.write(tmp_path / f'c{suffix}')
    np.testing.assert_array_equal(read_points(tmp_path / f'c{suffix}'), exact)


def test_las_decimal_scale_matches_laspy(tmp_path, cloud):
    header = laspy.LasHeader(point_format=1, version='1.4')
    header.scales = np.array([0.001, 0.001, 0.001])
    header.offsets = np.array([0.5, 0.25, 0.0])
    las = laspy.LasData(header)
    las.x, las.y, las.z = cloud.T
    las.write(tmp_path / 'c.las')
    back = laspy.read(tmp_path / 'c.las')
    expected = np.column_stack([back.x, back.y, back.z])
    points = read_points(tmp_path / 'c.las')
    np.testing.assert_array_equal(points, expected)
    assert np.abs(points - cloud).max() <= 0.0005 + 1e-9


def test_extension_is_case_insensitive(tmp_path, cloud):
    np.save(tmp_path / 'c.npy', cloud)
    (tmp_path / 'c.npy').rename(tmp_path / 'C.NPY')
    np.testing.assert_array_equal(read_points(tmp_path / 'C.NPY'), cloud)


# --- malformed input ----------------------------------------------------------------------------

def _message(path) -> str:
    with pytest.raises(PointCloudFormatError) as info:
        read_points(path)
    message = str(info.value)
    assert '\n' not in message and str(path) in message
    return message


def test_missing_file_and_directory_and_unknown_extension(tmp_path):
    assert 'no such file' in _message(tmp_path / 'nope.ply')
    (tmp_path / 'd.ply').mkdir()
    assert 'directory' in _message(tmp_path / 'd.ply')
    (tmp_path / 'c.obj').write_text('v 1 2 3\n')
    message = _message(tmp_path / 'c.obj')
    assert 'unknown point-cloud extension .obj' in message and 'PLY' in message
    (tmp_path / 'noext').write_text('1 2 3\n')
    assert 'extension (none)' in _message(tmp_path / 'noext')


@pytest.mark.parametrize('content,expected', [
    (b'', 'does not start with "ply"'),
    (b'PK\x03\x04 not a ply', 'does not start with "ply"'),
    (b'ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n', 'no "end_header"'),
    (b'ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n'
     b'end_header\n1 2\n', 'no z property'),
    (b'ply\nformat binary_middle_endian 1.0\nend_header\n', 'unsupported format line'),
    (b'ply\nelement vertex 1\nproperty float x\nend_header\n', 'no "format" line'),
    (b'ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n',
     "unknown property type 'float128'"),
    (b'ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int v\nend_header\n3 0 1 2\n',
     'no "vertex" element'),
    (b'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n'
     b'property float z\nend_header\n1 2 3\n4 5 6\n', 'announces 3 vertices, found 2'),
    (b'ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n'
     b'property float z\nend_header\n1 two 3\n', 'bad vertex data'),
    (b'ply\nformat binary_little_endian 1.0\nelement vertex 10\nproperty float x\n'
     b'property float y\nproperty float z\nend_header\n' + bytes(100),
     '10 vertices need 120 bytes of data, found 100'),
])
def test_malformed_ply(tmp_path, content, expected):
    path = tmp_path / 'bad.ply'
    path.write_bytes(content)
    assert expected in _message(path)


def test_ply_without_vertices_has_no_points(tmp_path):
    path = _ply_by_hand(tmp_path / 'e.ply', 'binary_little_endian',
                        _vertex_rows(np.empty((0, 3))), PLY_TYPES)
    assert 'contains no points' in _message(path)


@pytest.mark.parametrize('content,expected', [
    (b'VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 1\n', 'no DATA line'),
    (b'FIELDS x y\nSIZE 4 4\nTYPE F F\nPOINTS 1\nDATA ascii\n1 2\n', 'no z field'),
    (b'FIELDS x y z\nSIZE 4 4\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 3\n', 'different lengths'),
    (b'FIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 3\n',
     'unsupported TYPE F SIZE 3'),
    (b'FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 1\nDATA zip\n', "unsupported DATA 'zip'"),
    (b'FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS many\nDATA ascii\n',
     'POINTS must hold integers'),
    (b'FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 2\nDATA ascii\n1 2 3\n',
     'announces 2 points, found 1'),
    (b'FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 4\nDATA binary\n' + bytes(20),
     '4 points need 48 bytes of data, found 20'),
    (b'FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 4\nDATA binary_compressed\n' + bytes(20),
     'corrupt binary_compressed data'),
])
def test_malformed_pcd(tmp_path, content, expected):
    path = tmp_path / 'bad.pcd'
    path.write_bytes(content)
    assert expected in _message(path)


@pytest.mark.parametrize('content,expected', [
    ('x y z\nX Y Z\n1 2 3\n', 'line 2 does not start with three numbers'),
    ('1 2 3\n4 5\n', 'not a valid point list'),
    ('1,2,3\n4,five,6\n', 'not a valid point list'),
    ('# only comments\n\n', 'contains no points'),
    ('x,y,z\n', 'contains no points'),
])
def test_malformed_text(tmp_path, content, expected):
    path = tmp_path / 'bad.xyz'
    path.write_text(content)
    assert expected in _message(path)


def test_malformed_npy(tmp_path):
    np.save(tmp_path / 'two.npy', np.zeros((5, 2)))
    assert 'expected an array of shape (N, 3) or (N, >=3), got (5, 2)' in _message(
        tmp_path / 'two.npy')
    np.save(tmp_path / 'flat.npy', np.zeros(9))
    assert 'got (9,)' in _message(tmp_path / 'flat.npy')
    np.save(tmp_path / 'empty.npy', np.zeros((0, 3)))
    assert 'contains no points' in _message(tmp_path / 'empty.npy')
    np.save(tmp_path / 'str.npy', np.array([['a', 'b', 'c']]))
    assert 'real numeric array' in _message(tmp_path / 'str.npy')
    np.save(tmp_path / 'obj.npy', np.array([[1, None, 3]], dtype=object), allow_pickle=True)
    assert 'not a valid .npy array file' in _message(tmp_path / 'obj.npy')
    (tmp_path / 'junk.npy').write_bytes(b'\x93NUMPY garbage')
    assert 'not a valid .npy array file' in _message(tmp_path / 'junk.npy')


@pytest.mark.parametrize('suffix', ['.las', '.laz'])
def test_malformed_las(tmp_path, suffix):
    path = tmp_path / f'bad{suffix}'
    path.write_bytes(b'LASF' + bytes(50))
    kind = suffix[1:].upper()
    assert f'not a valid {kind} file' in _message(path)


# --- E57 ----------------------------------------------------------------------------------------

def _e57_by_hand(path: Path, scans: list[tuple[dict, tuple | None]],
                 scale: float | None = None) -> Path:
    """An E57 file written with libE57 itself (pye57's bindings), one data3D entry per scan.

    Each scan is (fields, pose): fields maps E57 point-field names to arrays (coordinates as
    double, or as scaled integers of ``scale`` [m] as many scanners export them; intensity as
    single; ``*InvalidState`` as integers 0-2); pose is (quaternion w x y z, translation) or
    None for a scan without a pose.
    """
    import uuid

    import pye57
    from pye57 import libe57

    with pye57.E57(str(path), mode='w') as e57:
        imf = e57.image_file
        for fields, pose in scans:
            node = libe57.StructureNode(imf)
            node.set('guid', libe57.StringNode(imf, f'{{{uuid.uuid4()}}}'))
            if pose is not None:
                pose_node = libe57.StructureNode(imf)
                for name, values, keys in (('rotation', pose[0], 'wxyz'),
                                           ('translation', pose[1], 'xyz')):
                    part = libe57.StructureNode(imf)
                    for key, value in zip(keys, values):
                        part.set(key, libe57.FloatNode(imf, float(value)))
                    pose_node.set(name, part)
                node.set('pose', pose_node)
            prototype = libe57.StructureNode(imf)
            for name in fields:
                if name.endswith('InvalidState'):
                    prototype.set(name, libe57.IntegerNode(imf, 0, 0, 2))
                elif name == 'intensity':
                    prototype.set(name, libe57.FloatNode(imf, 0.0, libe57.E57_SINGLE, 0.0, 1.0))
                elif scale is not None:
                    prototype.set(name, libe57.ScaledIntegerNode(imf, 0, -10 ** 9, 10 ** 9,
                                                                 scale, 0.0))
                else:
                    prototype.set(name, libe57.FloatNode(imf, 0.0, libe57.E57_DOUBLE))
            points = libe57.CompressedVectorNode(imf, prototype, libe57.VectorNode(imf, True))
            node.set('points', points)
            e57.data3d.append(node)
            n = len(next(iter(fields.values())))
            arrays, buffers = e57.make_buffers(list(fields), max(n, 1))
            for name, values in fields.items():
                arrays[name][:n] = values
            writer = points.writer(buffers)
            if n:
                writer.write(n)
            writer.close()
    return path


def _rotation(q) -> np.ndarray:
    """The rotation of quaternion (w, x, y, z) by pyquaternion (an independent formula)."""
    from pyquaternion import Quaternion

    return Quaternion(np.asarray(q, dtype=float)).normalised.rotation_matrix


@pytest.mark.parametrize('chunk', [None, 7])
def test_e57_scans_are_moved_into_the_files_frame_by_their_poses(tmp_path, cloud, chunk,
                                                                 monkeypatch):
    # two stations of one floor: each scan in its own frame, its pose into the file's frame;
    # a third scan has no pose (identity). The reader puts them in file order, read in one
    # chunk or in chunks of 7 points
    if chunk is not None:
        monkeypatch.setattr('room_segmentation.io.e57.CHUNK', chunk)
    a, b, c = cloud[:80], cloud[80:150], cloud[150:]
    q1 = np.array([np.cos(0.35), 0.0, 0.0, np.sin(0.35)])         # 40 deg about z
    q2 = np.array([0.9, 0.1, -0.2, 0.3])                            # not normalised
    t1, t2 = np.array([12.5, -3.0, 0.2]), np.array([-400.0, 250.0, 1.5])
    xyz = ('cartesianX', 'cartesianY', 'cartesianZ')
    path = _e57_by_hand(tmp_path / 'floor.e57', [
        (dict(zip(xyz, a.T)), (q1, t1)), (dict(zip(xyz, b.T)), (q2, t2)),
        (dict(zip(xyz, c.T)), None)])
    expected = np.concatenate([a @ _rotation(q1).T + t1, b @ _rotation(q2).T + t2, c])
    points = read_points(path)
    assert points.dtype == np.float64 and points.shape == (200, 3)
    np.testing.assert_allclose(points, expected, rtol=0, atol=1e-9)
    # the upper-case extension too
    path.rename(tmp_path / 'FLOOR.E57')
    np.testing.assert_allclose(read_points(tmp_path / 'FLOOR.E57'), expected, rtol=0, atol=1e-9)


def test_e57_scaled_integer_coordinates_and_other_fields(tmp_path, cloud):
    # coordinates stored as integers of 1 mm and an intensity per point, as scanners export
    millimetres = np.round(cloud * 1000.0) / 1000.0
    fields = dict(zip(('cartesianX', 'cartesianY', 'cartesianZ'), millimetres.T))
    fields['intensity'] = np.linspace(0.0, 1.0, len(cloud))
    path = _e57_by_hand(tmp_path / 'mm.e57', [(fields, None)], scale=0.001)
    np.testing.assert_allclose(read_points(path), millimetres, rtol=0, atol=1e-9)


def test_e57_written_by_pye57_reads_back(tmp_path, cloud):
    # pye57's own writer (single-precision coordinates, a pose, every state valid)
    import pye57

    q, t = np.array([0.0, 0.0, 0.0, 1.0]), np.array([1.0, 2.0, 3.0])   # 180 deg about z
    with pye57.E57(str(tmp_path / 'w.e57'), mode='w') as e57:
        e57.write_scan_raw({'cartesianX': cloud[:, 0], 'cartesianY': cloud[:, 1],
                            'cartesianZ': cloud[:, 2],
                            'cartesianInvalidState': np.zeros(len(cloud), dtype=np.int8)},
                           rotation=q, translation=t)
    expected = np.column_stack([-cloud[:, 0], -cloud[:, 1], cloud[:, 2]]) + t
    np.testing.assert_allclose(read_points(tmp_path / 'w.e57'), expected, rtol=0, atol=1e-5)


def test_e57_spherical_scan_and_points_without_a_return(tmp_path, monkeypatch):
    # a terrestrial scanner's native grid: range, azimuth, elevation; state 1 (direction only)
    # and 2 (no return) are NaN, so the points keep the file's order and count (read in
    # chunks of 2 points: a chunk's states go with its points)
    monkeypatch.setattr('room_segmentation.io.e57.CHUNK', 2)
    rng = np.array([2.0, 3.0, 4.0, 5.0, 1.0])
    azimuth = np.radians([90.0, 0.0, 180.0, 45.0, 10.0])
    elevation = np.radians([0.0, 30.0, -90.0, 0.0, 0.0])
    state = np.array([0, 0, 0, 1, 2])
    path = _e57_by_hand(tmp_path / 's.e57', [({
        'sphericalRange': rng, 'sphericalAzimuth': azimuth, 'sphericalElevation': elevation,
        'sphericalInvalidState': state}, (np.array([1.0, 0, 0, 0]), np.array([10.0, 0, 1.0])))])
    points = read_points(path)
    assert points.shape == (5, 3)
    by_hand = np.array([[0.0, 2.0, 0.0], [3.0 * np.cos(np.radians(30)), 0.0, 1.5],
                        [0.0, 0.0, -4.0]]) + [10.0, 0.0, 1.0]
    np.testing.assert_allclose(points[:3], by_hand, rtol=0, atol=1e-12)
    assert np.isnan(points[3:]).all()


def test_e57_with_no_points_or_without_coordinates(tmp_path):
    path = _e57_by_hand(tmp_path / 'none.e57', [])
    assert 'contains no points' in _message(path)
    path = _e57_by_hand(tmp_path / 'empty_scan.e57', [(
        {'cartesianX': np.zeros(0), 'cartesianY': np.zeros(0), 'cartesianZ': np.zeros(0)}, None)])
    assert 'contains no points' in _message(path)
    path = _e57_by_hand(tmp_path / 'xy.e57', [(
        {'cartesianX': np.ones(3), 'cartesianY': np.ones(3)}, None)])
    message = _message(path)
    assert 'scan 0 has neither cartesianX/Y/Z' in message and 'cartesianX, cartesianY' in message


def test_e57_zero_quaternion_is_a_clear_error(tmp_path, cloud):
    xyz = ('cartesianX', 'cartesianY', 'cartesianZ')
    path = _e57_by_hand(tmp_path / 'q.e57', [(dict(zip(xyz, cloud.T)),
                                              (np.zeros(4), np.zeros(3)))])
    assert 'is not a rotation quaternion' in _message(path)


def test_malformed_e57(tmp_path, cloud):
    (tmp_path / 'junk.e57').write_bytes(b'not an e57 file at all')
    assert 'not an E57 file' in _message(tmp_path / 'junk.e57')
    (tmp_path / 'empty.e57').write_bytes(b'')
    assert 'not an E57 file' in _message(tmp_path / 'empty.e57')
    (tmp_path / 'header.e57').write_bytes(b'ASTM-E57' + bytes(40))
    assert 'unreadable E57 file' in _message(tmp_path / 'header.e57')
    xyz = ('cartesianX', 'cartesianY', 'cartesianZ')
    good = _e57_by_hand(tmp_path / 'good.e57', [(dict(zip(xyz, cloud.T)), None)]).read_bytes()
    (tmp_path / 'cut.e57').write_bytes(good[:len(good) // 2])
    assert 'unreadable E57 file' in _message(tmp_path / 'cut.e57')
    flipped = bytearray(good)
    flipped[len(good) // 3] ^= 0xFF                 # a page whose checksum no longer matches
    (tmp_path / 'flip.e57').write_bytes(bytes(flipped))
    assert 'checksum mismatch' in _message(tmp_path / 'flip.e57')


def test_e57_without_pye57_is_one_line(tmp_path, cloud, monkeypatch):
    import sys

    xyz = ('cartesianX', 'cartesianY', 'cartesianZ')
    path = _e57_by_hand(tmp_path / 'c.e57', [(dict(zip(xyz, cloud.T)), None)])
    monkeypatch.setitem(sys.modules, 'pye57', None)            # import pye57 -> ImportError
    assert 'reading E57 needs the pye57 package' in _message(path)
