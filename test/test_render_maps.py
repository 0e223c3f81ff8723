"""PF-map and room-map pictures: size, colour bar, orientation, colours and room ids."""

import os

import matplotlib
import numpy as np
from PIL import Image
import pytest

from room_segmentation.core import Segmentation, SegmentationParams, VoxelGrid
from room_segmentation.render import render_pf_map, render_room_map, room_colours, room_label_cells

VOXEL = 0.2
ORIGIN = np.array([-3.0, 5.0, 0.0])


def _pf_map():
    """(40, 30) PF map [m]: ramp 0 -> 2 along x in a block, NaN elsewhere."""
    pf = np.full((40, 30), np.nan, dtype=np.float32)
    pf[5:35, 5:25] = np.linspace(0.0, 2.0, 30)[:, None]
    return pf


def _l_shaped_room_map():
    """Room 0 is an L (its bounding-box centre lies outside it); room 1 a rectangle."""
    room_map = np.full((40, 30), -1, dtype=np.int32)
    room_map[5:35, 5:10] = 0
    room_map[5:10, 5:25] = 0
    room_map[15:35, 14:25] = 1
    return room_map


def _segmentation(pf_map, room_map):
    nx, ny = pf_map.shape
    return Segmentation(
        labels=np.zeros(0, np.int32), grid=VoxelGrid(ORIGIN, VOXEL, (nx, ny, 4)),
        pf_map=pf_map, room_map=room_map, rooms=[], dominant_directions=np.eye(3)[:2],
        interior_mask=np.zeros((nx, ny, 4), bool), busy=np.zeros((nx, ny, 4), bool),
        potential_field=np.zeros((nx, ny, 4), np.float32), params=SegmentationParams())


def _rgb(path):
    with Image.open(path) as image:
        assert image.format == 'PNG'
        return np.asarray(image.convert('RGB')).astype(int)


def _jet(value):
    return np.array(matplotlib.colormaps['jet'](value)[:3]) * 255


@pytest.mark.parametrize('size', [(1000, 800), (640, 480)])
def test_pf_map_size_and_colour_bar(tmp_path, size):
    picture = render_pf_map(_pf_map(), tmp_path / 'pf.png', voxel_size=VOXEL, size_px=size)
    rgb = _rgb(tmp_path / 'pf.png')
    assert rgb.shape == (size[1], size[0], 3) and picture.size_px == size
    left, top, right, bottom = picture.colorbar_px
    assert picture.axes_px[2] < left < right <= size[0]
    column = rgb[int(top) + 3:int(bottom) - 3, int((left + right) / 2)]
    np.testing.assert_allclose(column[0], _jet(1.0), atol=12)    # top: high PF, dark red
    np.testing.assert_allclose(column[-1], _jet(0.0), atol=12)   # bottom: low PF, dark blue
    # read the bar back through the jet colour map: values rise from bottom to top
    table = np.array([_jet(v) for v in np.linspace(0, 1, 256)])
    values = np.argmin(((column[::-1, None, :] - table[None]) ** 2).sum(-1), axis=1) / 255
    assert values[0] < 0.05 and values[-1] > 0.95
    assert (np.diff(values) >= -0.01).all()
    assert len(np.unique(column, axis=0)) > 0.25 * len(column)


def test_pf_map_orientation_values_and_nan_white(tmp_path):
    pf = _pf_map()
    seg = _segmentation(pf, _l_shaped_room_map())
    picture = render_pf_map(seg, tmp_path / 'pf.png')
    rgb = _rgb(tmp_path / 'pf.png')
    # view cropped to the finite block plus 3 cells, in metres from the grid origin
    assert picture.extent_m == pytest.approx((ORIGIN[0] + 2 * VOXEL, ORIGIN[0] + 38 * VOXEL,
                                              ORIGIN[1] + 2 * VOXEL, ORIGIN[1] + 28 * VOXEL))
    for i, j in [(5, 5), (34, 5), (34, 24), (20, 12), (6, 24)]:
        x, y = ORIGIN[:2] + (np.array([i, j]) + 0.5) * VOXEL
        col, row = picture.pixel_of(x, y)
        np.testing.assert_allclose(rgb[row, col], _jet(pf[i, j] / 2.0), atol=14)
    # x to the right: the right end of the ramp (high) is right of the left end (low)
    col_low, _ = picture.pixel_of(*(ORIGIN[:2] + (np.array([5, 15]) + 0.5) * VOXEL))
    col_high, _ = picture.pixel_of(*(ORIGIN[:2] + (np.array([34, 15]) + 0.5) * VOXEL))
    assert col_high > col_low
    col, row = picture.pixel_of(*(ORIGIN[:2] + (np.array([3, 3]) + 0.5) * VOXEL))
    np.testing.assert_array_equal(rgb[row, col], [255, 255, 255])


def test_label_cells_lie_inside_l_shaped_rooms():
    room_map = _l_shaped_room_map()
    cells = room_label_cells(room_map)
    assert set(cells) == {0, 1}
    for room_id, (i, j) in cells.items():
        assert room_map[i, j] == room_id
    # the L's cell is deep inside one arm: at least 2 cells from any other label
    i, j = cells[0]
    assert (room_map[i - 2:i + 3, j - 2:j + 3] == 0).all()
    assert cells[1] == (25, 19) or cells[1] == (24, 19)  # centre of the 20 x 11 rectangle


def test_room_map_colours_orientation_and_ids(tmp_path):
    room_map = _l_shaped_room_map()
    picture = render_room_map(room_map, tmp_path / 'rooms.png', origin=ORIGIN,
                              voxel_size=VOXEL, size_px=(900, 700))
    rgb = _rgb(tmp_path / 'rooms.png')
    assert rgb.shape == (700, 900, 3) and picture.colorbar_px is None
    palette = room_colours(np.array([0, 1]))

    def cell_px(i, j):
        return picture.pixel_of(*(ORIGIN[:2] + (np.array([i, j]) + 0.5) * VOXEL))

    for (i, j), room_id in [((30, 6), 0), ((6, 22), 0), ((33, 15), 1), ((16, 23), 1)]:
        col, row = cell_px(i, j)
        np.testing.assert_array_equal(rgb[row, col], palette[room_id])
    col, row = cell_px(12, 12)
    np.testing.assert_array_equal(rgb[row, col], [255, 255, 255])
    # y up: cell (6, 22) of room 0 is drawn above cell (30, 6)
    assert cell_px(6, 22)[1] < cell_px(30, 6)[1]
    for room_id, (i, j) in picture.label_cells.items():
        col, row = cell_px(i, j)
        window = rgb[row - 6:row + 7, col - 6:col + 7]
        assert (window.sum(axis=2) < 150).sum() >= 5, f'no dark id text for room {room_id}'


def test_room_map_of_segmentation_greys_unlabelled_interior(tmp_path):
    pf, room_map = _pf_map(), _l_shaped_room_map()
    picture = render_room_map(_segmentation(pf, room_map), tmp_path / 'rooms.png')
    rgb = _rgb(tmp_path / 'rooms.png')
    col, row = picture.pixel_of(*(ORIGIN[:2] + (np.array([20, 12]) + 0.5) * VOXEL))
    assert room_map[20, 12] == -1 and np.isfinite(pf[20, 12])
    np.testing.assert_array_equal(rgb[row, col], [209, 209, 209])


def test_render_errors_leave_no_file(tmp_path):
    with pytest.raises(ValueError, match='voxel_size'):
        render_pf_map(_pf_map(), tmp_path / 'pf.png')
    with pytest.raises(ValueError, match='non-empty 2D array'):
        render_room_map(np.zeros(5, int), tmp_path / 'r.png', voxel_size=0.1)
    with pytest.raises(FileNotFoundError):
        render_pf_map(_pf_map(), tmp_path / 'missing' / 'pf.png', voxel_size=VOXEL)
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize('shape,expected', [((500, 50), (1000, 400)), ((50, 500), (1000, 1400)),
                                            ((100, 80), (1000, 730))])
def test_default_size_follows_the_map_aspect(tmp_path, shape, expected):
    pf = np.ones(shape, dtype=np.float32)
    pf[0, 0] = 0.0
    picture = render_pf_map(pf, tmp_path / 'pf.png', voxel_size=0.1)
    assert picture.size_px == expected
    assert _rgb(tmp_path / 'pf.png').shape == (expected[1], expected[0], 3)
    picture = render_room_map(np.zeros(shape, np.int32), tmp_path / 'r.png', voxel_size=0.1)
    assert picture.size_px == expected
