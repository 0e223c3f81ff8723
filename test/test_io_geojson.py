"""Room outlines as GeoJSON: geometry types, metres, closed rings, properties."""

import json

from core_fixtures import map_segmentation
import numpy as np

from room_segmentation.core.result import Room, VoxelGrid
from room_segmentation.io.geojson import room_features, write_room_outlines


def _room(room_id, cells, floor, height=float('nan')):
    # a stray point 0.3 m under the floor: bbox_min, not the floor height
    return Room(room_id=room_id, point_count=10 * room_id + 1, area_m2=cells * 0.25,
                centroid=np.zeros(3), bbox_min=np.array([0.0, 0.0, floor - 0.3]),
                bbox_max=np.ones(3), height_m=height, volume_m3=height * cells * 0.25,
                floor_z=floor)


def test_polygon_with_a_hole_multipolygon_and_a_room_off_the_map(tmp_path):
    # 0.5 m cells from (100, 200): room 0 a 3 x 3 block with its centre missing (a hole),
    # room 1 in two pieces, room 2 has points but no cell on the map
    room_map = np.full((8, 4), -1)
    room_map[0:3, 0:3] = 0
    room_map[1, 1] = -1
    room_map[4, 0] = room_map[6:8, 2:4] = 1
    seg = map_segmentation(VoxelGrid(np.array([100.0, 200.0, 0.0]), 0.5, (8, 4, 6)), room_map,
                           [_room(0, 8, 0.05, 2.5), _room(1, 5, 0.1),
                            _room(2, 0, float('nan'))])
    features = room_features(seg)
    assert [f['id'] for f in features] == [0, 1, 2]
    block, pieces, off = (f['geometry'] for f in features)
    assert block['type'] == 'Polygon' and len(block['coordinates']) == 2     # outer + hole
    outer, hole = (np.array(r) for r in block['coordinates'])
    assert np.array_equal(outer[0], outer[-1]) and np.array_equal(hole[0], hole[-1])
    assert outer.min(axis=0).tolist() == [100.0, 200.0]
    assert outer.max(axis=0).tolist() == [101.5, 201.5]
    assert hole.min(axis=0).tolist() == [100.5, 200.5]
    assert pieces['type'] == 'MultiPolygon' and len(pieces['coordinates']) == 2
    first = np.array(pieces['coordinates'][0][0])            # the larger piece first
    assert first.min(axis=0).tolist() == [103.0, 201.0]
    assert off is None
    assert features[0]['properties']['height_m'] == 2.5
    assert features[0]['properties']['volume_m3'] == 5.0
    assert features[1]['properties'] == {'room_id': 1, 'storey': 0, 'area_m2': 1.25,
                                         'point_count': 11, 'floor_z': 0.1,
                                         'height_m': None, 'volume_m3': None}  # not seen
    assert features[0]['properties']['floor_z'] == 0.05
    assert features[2]['properties']['floor_z'] is None                     # no floor seen
    write_room_outlines(tmp_path / 'r.geojson', seg, up='y')
    collection = json.loads((tmp_path / 'r.geojson').read_text())
    assert collection['type'] == 'FeatureCollection'
    assert collection['features'] == json.loads(json.dumps(features))
    assert collection['properties']['coordinate_frame'] == 'input x, -z (the input is y-up)'
