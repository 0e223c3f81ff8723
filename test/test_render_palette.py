"""Room palette: deterministic, distinct neighbours, grey for no room."""

import numpy as np

from room_segmentation.render import UNLABELLED_GREY, room_colours


def _distance(a, b):
    return np.linalg.norm(a.astype(float) - b.astype(float), axis=-1)


def test_shape_dtype_and_determinism():
    ids = np.array([3, -1, 0, 3, 17])
    colours = room_colours(ids)
    assert colours.shape == (5, 3) and colours.dtype == np.uint8
    np.testing.assert_array_equal(colours, room_colours(ids))
    np.testing.assert_array_equal(colours[0], colours[3])
    np.testing.assert_array_equal(room_colours(np.array([0, 1, 2])),
                                  [[242, 36, 36], [85, 131, 242], [141, 242, 0]])
    assert room_colours(np.array([], dtype=int)).shape == (0, 3)


def test_negative_ids_are_grey_and_rooms_are_not():
    np.testing.assert_array_equal(room_colours(np.array([-1, -5])), [UNLABELLED_GREY] * 2)
    rooms = room_colours(np.arange(2000))
    assert _distance(rooms, UNLABELLED_GREY).min() > 80


def test_neighbouring_ids_are_visually_distinct():
    rooms = room_colours(np.arange(2000))
    assert _distance(rooms[1:], rooms[:-1]).min() > 150
    assert len(np.unique(rooms, axis=0)) == 2000
    first = rooms[:10]
    pairwise = _distance(first[:, None], first[None])
    np.fill_diagonal(pairwise, np.inf)
    assert pairwise.min() > 55
