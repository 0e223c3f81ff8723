"""End-to-end ``room-segmentation segment`` on a small synthetic two-room building."""

import json
import os
import subprocess
import sys

import numpy as np
from PIL import Image
import pytest
from sklearn.metrics import adjusted_rand_score

from room_segmentation import __version__, cli
from room_segmentation.core import SegmentationParams
from room_segmentation.io import read_points, write_ply
from room_segmentation.render.palette import room_colours
from room_segmentation.simulation import simulate, two_room_layout

PLY_ROW = np.dtype([('x', '<f4'), ('y', '<f4'), ('z', '<f4'), ('room_id', '<i4'),
                    ('red', 'u1'), ('green', 'u1'), ('blue', 'u1')])


def two_room_building(seed: int = 0, density: float = 250.0):
    """Two 5 m x 4 m x 2.6 m rooms side by side, a 0.9 m x 2 m door in the shared wall.

    Surfaces are sampled uniformly (``density`` points per m2) with 5 mm noise.

    Returns
    -------
    points : (N, 3) float64 [m], z up
    gt : (N,) int32
        0 = west room (x < 5 m), 1 = east room.
    """
    rng = np.random.default_rng(seed)
    width, depth, height = 10.0, 4.0, 2.6

    def sample(area, corner, du, dv):
        u = rng.random((int(area * density), 2))
        return np.asarray(corner) + u[:, :1] * np.asarray(du) + u[:, 1:] * np.asarray(dv)

    surfaces = [sample(width * depth, (0, 0, z), (width, 0, 0), (0, depth, 0))
                for z in (0.0, height)]
    surfaces += [sample(width * height, (0, y, 0), (width, 0, 0), (0, 0, height))
                 for y in (0.0, depth)]
    surfaces += [sample(depth * height, (x, 0, 0), (0, depth, 0), (0, 0, height))
                 for x in (0.0, width, 4.9, 5.1)]
    points = np.concatenate(surfaces)
    in_door = ((np.abs(points[:, 0] - 5.0) < 0.2) & (points[:, 1] > 1.5)
               & (points[:, 1] < 2.4) & (points[:, 2] > 0.0) & (points[:, 2] < 2.0))
    points = points[~in_door] + rng.normal(0.0, 0.005, size=(int((~in_door).sum()), 3))
    return points, (points[:, 0] > 5.0).astype(np.int32)


@pytest.fixture(scope='module')
def building(tmp_path_factory):
    folder = tmp_path_factory.mktemp('building')
    points, gt = two_room_building()
    write_ply(folder / 'building.ply', points, double=True)
    return folder, points, gt


def _segment(folder, *extra):
    args = [sys.executable, '-m', 'room_segmentation.cli', 'segment', 'building.ply',
            '-o', 'out/rooms.ply', '--labels', 'out/labels.npy', '--pf-map', 'out/pf.png',
            '--room-map', 'out/rooms.png', '--report', 'out/report.json', *extra]
    (folder / 'out').mkdir(exist_ok=True)
    return subprocess.run(args, cwd=folder, capture_output=True, text=True, timeout=600)


def _png_size(path):
    with Image.open(path) as image:
        assert image.format == 'PNG'
        image.load()
        return image.size


def test_outlines_are_geojson_polygons_of_the_room_map(building, tmp_path):
    # each room's outline encloses its room-map cells: the shoelace area is area_m2 and the
    # room's points (away from the walls) fall inside it, in metres of the input frame
    from room_segmentation.core.outlines import ring_area
    from room_segmentation.simulation.geometry import points_in_polygon

    folder, points, gt = building
    for up, cloud in (('z', points), ('y', np.column_stack([points[:, 0], points[:, 2],
                                                            -points[:, 1]]))):
        source = tmp_path / f'{up}.npy'
        np.save(source, cloud)
        code = cli.main(['segment', str(source), '--outlines', str(tmp_path / f'{up}.geojson'),
                         '--labels', str(tmp_path / f'{up}_labels.npy'),
                         '--report', str(tmp_path / f'{up}.json'), '--up', up, '--quiet'])
        assert code == 0
        collection = json.loads((tmp_path / f'{up}.geojson').read_text())
        report = json.loads((tmp_path / f'{up}.json').read_text())
        labels = np.load(tmp_path / f'{up}_labels.npy')
        assert collection['type'] == 'FeatureCollection'
        assert collection['properties']['coordinate_units'] == 'm'
        assert ('-z' in collection['properties']['coordinate_frame']) == (up == 'y')
        assert [f['id'] for f in collection['features']] == [r['id'] for r in report['rooms']]
        assert len(collection['features']) == 2
        for feature, room in zip(collection['features'], report['rooms']):
            assert feature['geometry']['type'] == 'Polygon'
            assert feature['properties']['area_m2'] == room['area_m2']
            assert feature['properties']['storey'] == 0
            rings = [np.asarray(r) for r in feature['geometry']['coordinates']]
            assert all(np.array_equal(r[0], r[-1]) for r in rings)          # closed
            area = sum(ring_area(r[:-1]) for r in rings)
            assert area == pytest.approx(room['area_m2'], abs=1e-3)
            # the plan of the z-up frame: x, y (z up) or x, -z (y up) of the input
            plan = points[:, :2]                    # the same building, so the same plan
            mine = (labels == room['id']) & (gt == gt[labels == room['id']][0])
            deep = mine & (np.abs(points[:, 0] - 5.0) > 0.5) & (points[:, 0] > 0.5) \
                & (points[:, 0] < 9.5) & (points[:, 1] > 0.5) & (points[:, 1] < 3.5)
            inside = np.zeros(int(deep.sum()), dtype=bool)
            for ring in rings:
                inside ^= points_in_polygon(plan[deep], ring[:-1])
            assert inside.mean() > 0.99
            # its room is inside the outline's box: 4-5 m by 3-4 m, about 20 m2 each
            lo, hi = rings[0].min(axis=0), rings[0].max(axis=0)
            assert 4.0 < hi[0] - lo[0] < 5.2 and 3.0 < hi[1] - lo[1] < 4.2


def test_outline_tolerance_simplifies_the_geojson_and_neighbours_stay_apart(building, tmp_path):
    from room_segmentation.core.outlines import ring_area
    from room_segmentation.simulation.geometry import points_in_polygon

    _, points, _ = building
    turn = np.radians(30.0)                          # oblique walls: staircases of cells
    rotation = np.array([[np.cos(turn), -np.sin(turn), 0], [np.sin(turn), np.cos(turn), 0],
                         [0, 0, 1]])
    points = points @ rotation.T
    np.save(tmp_path / 'turned.npy', points)
    counts, areas = {}, {}
    for tolerance in ('0', '0.2'):
        out = tmp_path / f'{tolerance}.geojson'
        assert cli.main(['segment', str(tmp_path / 'turned.npy'), '--outlines', str(out),
                         '--outline-tolerance', tolerance, '--quiet']) == 0
        collection = json.loads(out.read_text())
        assert collection['properties']['outline_tolerance_m'] == float(tolerance)
        rings = []                                  # per room, every ring of its pieces
        for f in collection['features']:
            geometry = f['geometry']
            pieces = (geometry['coordinates'] if geometry['type'] == 'MultiPolygon'
                      else [geometry['coordinates']])
            rings.append([np.asarray(r)[:-1] for piece in pieces for r in piece])
        counts[tolerance] = sum(len(r) for polygon in rings for r in polygon)
        areas[tolerance] = [sum(ring_area(r) for r in polygon) for polygon in rings]
        probes = np.random.default_rng(1).uniform(points[:, :2].min(0), points[:, :2].max(0),
                                                  (5000, 2))
        cover = np.zeros(len(probes), dtype=int)
        for polygon in rings:
            hit = np.zeros(len(probes), dtype=bool)
            for ring in polygon:
                hit ^= points_in_polygon(probes, ring)
            cover += hit
        assert cover.max() == 1                                 # the two rooms never overlap
    assert counts['0.2'] < counts['0']
    # the area moves by little: the wall between the rooms is shared, only the outer edge
    # is straightened
    assert np.allclose(areas['0.2'], areas['0'], rtol=0.05)


def test_an_e57_of_two_scans_gives_the_labels_of_the_same_points_in_ply(building, tmp_path):
    # the building as two E57 scans (the first half of the points in a frame turned 180 deg
    # about z, with that pose; the rest without a pose): read back exactly, the same labels
    import pye57

    folder, points, _ = building
    half = len(points) // 2
    local = np.column_stack([-points[:half, 0], -points[:half, 1], points[:half, 2]])
    path = str(tmp_path / 'building.e57')
    with pye57.E57(path, mode='w') as e57:
        for part, pose in ((local, ([0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0])),
                           (points[half:], None)):
            data = {'cartesianX': part[:, 0], 'cartesianY': part[:, 1],
                    'cartesianZ': part[:, 2]}
            if pose is None:
                e57.write_scan_raw(data)
            else:
                e57.write_scan_raw(data, rotation=np.array(pose[0]),
                                   translation=np.array(pose[1]))
    single = read_points(path)          # pye57 stores the coordinates as float32
    np.testing.assert_array_equal(single, points.astype(np.float32).astype(np.float64))
    np.save(tmp_path / 'single.npy', single)
    codes = [cli.main(['segment', str(source), '--labels', str(tmp_path / f'{name}.npy'),
                       '--quiet'])
             for name, source in (('e57', path), ('npy', tmp_path / 'single.npy'))]
    assert codes == [0, 0]
    labels = np.load(tmp_path / 'e57.npy')
    np.testing.assert_array_equal(labels, np.load(tmp_path / 'npy.npy'))
    assert len(labels) == len(points) and len(np.unique(labels[labels >= 0])) == 2


@pytest.mark.slow
def test_segment_writes_every_output_consistently(building):
    folder, points, gt = building
    result = _segment(folder, '--voxel-size', '0.2')
    assert result.returncode == 0, result.stderr
    out = folder / 'out'
    assert sorted(os.listdir(out)) == ['labels.npy', 'pf.png', 'report.json', 'rooms.ply',
                                       'rooms.png']
    # stdout: one summary line; stderr: progress lines only
    assert len(result.stdout.splitlines()) == 1 and 'rooms' in result.stdout
    progress = result.stderr.splitlines()
    assert progress and all(line.startswith('[room-segmentation] ') for line in progress)

    labels = np.load(out / 'labels.npy')
    assert labels.dtype == np.int32 and labels.shape == (len(points),)
    # quality floor: the two rooms are found (0.98 when written)
    assert len(np.unique(labels[labels >= 0])) == 2
    assert adjusted_rand_score(gt, labels) > 0.9
    head, body = (out / 'rooms.ply').read_bytes().split(b'end_header\n', 1)
    assert f'element vertex {len(points)}'.encode() in head
    rows = np.frombuffer(body, dtype=PLY_ROW)
    assert len(rows) == len(points)
    np.testing.assert_array_equal(rows['room_id'], labels)
    np.testing.assert_array_equal(np.column_stack([rows['red'], rows['green'], rows['blue']]),
                                  room_colours(labels))
    np.testing.assert_array_equal(read_points(out / 'rooms.ply'),
                                  points.astype(np.float32).astype(np.float64))

    report = json.loads((out / 'report.json').read_text())
    ids = sorted(np.unique(labels[labels >= 0]).tolist())
    assert report['n_rooms'] == len(report['rooms']) == len(ids) >= 1
    assert [room['id'] for room in report['rooms']] == ids
    for room in report['rooms']:
        assert room['point_count'] == int((labels == room['id']).sum())
        np.testing.assert_allclose(room['centroid'], points[labels == room['id']].mean(0),
                                   atol=1e-3)
        assert room['area_m2'] > 0
        assert room['height_m'] == pytest.approx(2.6, abs=0.03)           # 2.6 m rooms
        assert room['floor_z'] == pytest.approx(0.0, abs=0.03)            # on the floor
        assert room['volume_m3'] == pytest.approx(2.6 * room['area_m2'], rel=0.03)
    # the room graph: the two rooms meet at the door (x = 5 m, y 1.5-2.4 m, 0.9 m wide)
    doors = [c for c in report['connections'] if c['width_m'] >= 0.45]
    assert len(doors) == 1 and doors[0]['rooms'] == ids == [0, 1]
    assert np.hypot(doors[0]['centre'][0] - 5.0, doors[0]['centre'][1] - 1.95) < 0.3
    assert 0.5 <= doors[0]['width_m'] <= 1.2
    assert report['labelled_point_count'] == int((labels >= 0).sum())
    assert report['input'] == {'path': 'building.ply', 'point_count': len(points),
                               'finite_point_count': len(points), 'up_axis': 'z'}
    assert report['room_segmentation_version'] == __version__
    assert report['params'] == SegmentationParams(voxel_size=0.2).to_dict()
    assert [s['name'] for s in report['stages']] and all(
        s['seconds'] >= 0 and s['peak_rss_bytes'] > 0 for s in report['stages'])
    assert report['total']['wall_seconds'] >= report['total']['pipeline_seconds'] > 0

    for name in ('pf.png', 'rooms.png'):
        width, height = _png_size(out / name)
        assert width == 1000 and 400 <= height <= 1400
    with Image.open(out / 'pf.png') as image:
        assert len(np.unique(np.asarray(image.convert('RGB')).reshape(-1, 3), axis=0)) > 50


@pytest.mark.slow
def test_y_up_input_gives_the_same_labels_per_input_point(building, tmp_path):
    folder, points, _ = building
    z_up = cli.main(['segment', str(folder / 'building.ply'), '--labels',
                     str(tmp_path / 'z.npy'), '--quiet'])
    y_up_points = np.column_stack([points[:, 0], points[:, 2], -points[:, 1]])  # y is up
    np.save(tmp_path / 'y_up.npy', y_up_points)
    y_up = cli.main(['segment', str(tmp_path / 'y_up.npy'), '--up', 'y', '--labels',
                     str(tmp_path / 'y.npy'), '--report', str(tmp_path / 'y.json'), '--quiet'])
    assert z_up == y_up == 0
    np.testing.assert_array_equal(np.load(tmp_path / 'y.npy'), np.load(tmp_path / 'z.npy'))
    report = json.loads((tmp_path / 'y.json').read_text())
    labels = np.load(tmp_path / 'y.npy')
    for room in report['rooms']:  # reported in the input (y-up) frame
        np.testing.assert_allclose(room['centroid'],
                                   y_up_points[labels == room['id']].mean(0), atol=1e-3)


@pytest.mark.slow
def test_a_y_up_cloud_read_as_z_up_gets_a_warning(building, tmp_path, capsys):
    # a ray-cast scan of two rooms (34 % as many normals along z as along y when read
    # sideways, 2.7 times as many upright), written y-up; and the evenly sampled two rooms
    # (0.83: told by their largest plane, 0.65 of the largest facing y when sideways)
    points = simulate(two_room_layout(), seed=0, n_points=150_000).points
    np.save(tmp_path / 'y_up.npy', np.column_stack([points[:, 0], points[:, 2], -points[:, 1]]))
    np.save(tmp_path / 'z_up.npy', points)
    even = building[1]
    np.save(tmp_path / 'even_y_up.npy', np.column_stack([even[:, 0], even[:, 2], -even[:, 1]]))
    for name, extra, warned in (('y_up', [], True), ('y_up', ['--up', 'y'], False),
                                ('z_up', [], False), ('even_y_up', [], True)):
        code = cli.main(['segment', str(tmp_path / f'{name}.npy'), *extra, '--quiet',
                         '--report', str(tmp_path / 'report.json')])
        assert code == 0
        report = json.loads((tmp_path / 'report.json').read_text())
        lines = [line for line in capsys.readouterr().err.splitlines()
                 if line.startswith('room-segmentation: warning: ')]
        assert bool(lines) == warned == bool(report['warnings']), (name, extra)
        if warned:     # shown with --quiet too; names the shares and the fix
            assert all('the cloud may lie on its side' in w and '--up y' in w for w in lines)
            assert [w.split('warning: ', 1)[1] for w in lines] == report['warnings']


@pytest.mark.slow
def test_config_file_in_ros_layout_and_flag_override(building, tmp_path):
    folder, points, _ = building
    config = tmp_path / 'params.yaml'
    config.write_text('room_segmentation:\n  ros__parameters:\n    voxel_size: 0.25\n'
                      '    min_room_area: 2.0\n    up_axis: z\n    publish_markers: true\n')
    args = ['segment', str(folder / 'building.ply'), '--config', str(config), '--quiet']
    assert cli.main(args + ['--report', str(tmp_path / 'a.json')]) == 0
    params = json.loads((tmp_path / 'a.json').read_text())['params']
    assert params['voxel_size'] == 0.25 and params['min_room_area'] == 2.0
    assert cli.main(args + ['--voxel-size', '0.3', '--report', str(tmp_path / 'b.json')]) == 0
    params = json.loads((tmp_path / 'b.json').read_text())['params']
    assert params['voxel_size'] == 0.3 and params['min_room_area'] == 2.0


def test_quiet_suppresses_progress(building, tmp_path):
    folder, _, _ = building
    result = subprocess.run([sys.executable, '-m', 'room_segmentation.cli', 'segment',
                             str(folder / 'building.ply'), '--voxel-size', '0.3', '--quiet'],
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0 and result.stderr == ''
    assert len(result.stdout.splitlines()) == 1


def test_report_json_is_strict():
    report = {'rooms': [{'centroid': [float('nan'), 1.0, float('inf')]}], 'n': 2}
    assert cli._json_safe(report) == {'rooms': [{'centroid': [None, 1.0, None]}], 'n': 2}


@pytest.mark.slow
def test_two_storey_building_is_segmented_storey_by_storey(tmp_path):
    points, gt = two_room_building(seed=3)
    n = len(points)
    stacked = np.vstack([points, points + [0.0, 0.0, 2.9]])      # a 0.3 m slab
    write_ply(tmp_path / 'building.ply', stacked, double=True)
    # without --storey every storey is segmented alone, room ids unique across storeys
    result = _segment(tmp_path, '--quiet')
    assert result.returncode == 0, result.stderr
    assert '4 rooms on 2 storeys' in result.stdout
    out = tmp_path / 'out'
    assert sorted(p.name for p in out.iterdir()) == [
        'labels.npy', 'pf_storey0.png', 'pf_storey1.png', 'report.json', 'rooms.ply',
        'rooms_storey0.png', 'rooms_storey1.png']
    labels = np.load(out / 'labels.npy')
    report = json.loads((out / 'report.json').read_text())
    assert [s['storey'] for s in report['storeys']] == [0, 1]
    assert report['storeys'][1]['floor_z'] == pytest.approx(2.9, abs=0.2)
    for k, mine in ((0, slice(0, n)), (1, slice(n, None))):
        ids = set(report['storeys'][k]['room_ids'])
        assert len(ids) == 2 and {r['id'] for r in report['rooms'] if r['storey'] == k} == ids
        for room in (r for r in report['rooms'] if r['storey'] == k):   # on its own floor
            assert room['floor_z'] == pytest.approx(2.9 * k, abs=0.03), room
        keep = labels[mine] >= 0
        assert keep.mean() > 0.9 and set(labels[mine][keep]) == ids
        assert adjusted_rand_score(gt[keep], labels[mine][keep]) > 0.9
    for name in ('pf', 'rooms'):
        os.remove(out / f'{name}_storey0.png')
        os.remove(out / f'{name}_storey1.png')
    # --storey K segments storey K alone, the other storey's points get -1
    for k in (0, 1):
        result = _segment(tmp_path, '--quiet', '--storey', str(k))
        assert result.returncode == 0, result.stderr
        labels = np.load(tmp_path / 'out' / 'labels.npy')
        mine, other = (slice(0, n), slice(n, None)) if k == 0 else (slice(n, None), slice(0, n))
        assert (labels[other] == -1).all()
        keep = labels[mine] >= 0
        assert keep.mean() > 0.9
        assert adjusted_rand_score(gt[keep], labels[mine][keep]) > 0.9
        report = json.loads((tmp_path / 'out' / 'report.json').read_text())
        assert report['params']['storey'] == k and len(report['rooms']) == 2
        assert 'storeys' not in report and (out / 'pf.png').is_file()


def test_ids_from_an_earlier_run_keep_the_rooms_ids(tmp_path):
    # a first run's labelled PLY with its ids changed (as another run might have numbered
    # them), then a rescan: another scan draw of the same building, segmented afresh
    from room_segmentation.io import write_labelled_ply

    points, _ = two_room_building(seed=0)
    write_ply(tmp_path / 'building.ply', points, double=True)
    first = _segment(tmp_path, '--quiet')
    assert first.returncode == 0, first.stderr
    labels = np.load(tmp_path / 'out' / 'labels.npy')
    earlier = np.where(labels >= 0, 7 - labels, -1)            # rooms 0, 1 -> 7, 6
    write_labelled_ply(tmp_path / 'earlier.ply', points, earlier)
    rescan, _ = two_room_building(seed=5)
    write_ply(tmp_path / 'building.ply', rescan, double=True)
    result = _segment(tmp_path, '--quiet', '--ids-from', 'earlier.ply')
    assert result.returncode == 0, result.stderr
    carried = np.load(tmp_path / 'out' / 'labels.npy')
    assert sorted(set(carried[carried >= 0].tolist())) == [6, 7]
    # each room under the earlier run's id: x < 4.5 m is the west room in both scans
    west_before = np.bincount(earlier[(points[:, 0] < 4.5) & (earlier >= 0)]).argmax()
    west_now = rescan[:, 0] < 4.5
    assert np.bincount(carried[west_now & (carried >= 0)]).argmax() == west_before
    report = json.loads((tmp_path / 'out' / 'report.json').read_text())
    assert sorted(r['id'] for r in report['rooms']) == [6, 7]


@pytest.mark.parametrize('content, message', [
    (None, '--ids-from: missing.ply: no such file'),
    ('ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n'
     'property float z\nend_header\n0 0 0\n', 'needs x, y, z and room_id'),
])
def test_ids_from_a_bad_file_is_one_error_line(tmp_path, content, message):
    points, _ = two_room_building(seed=0)
    write_ply(tmp_path / 'building.ply', points, double=True)
    if content is not None:
        (tmp_path / 'missing.ply').write_text(content)
    result = _segment(tmp_path, '--quiet', '--ids-from', 'missing.ply')
    assert result.returncode == 1
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('room-segmentation: error: '), lines
    assert message in lines[0]
    assert not any((tmp_path / 'out').iterdir())              # nothing written
