"""Junction fragments given back to the rooms around them (core/fragments.py)."""

import numpy as np
import pytest

from room_segmentation.core import SegmentationParams
from room_segmentation.core.fragments import (
    dissolve_junction_fragments,
    edge_census,
    junction_fragments,
)

S = 0.18                                             # cell edge [m]


def _dissolve(room, max_area=6.0, share=0.45):
    return dissolve_junction_fragments(room, S, max_area, share)


def _two_rooms():
    """Two 5 x 4 m rooms (ids 0 and 1) either side of a wall at x cell 30, a 1 m door in it.

    Returns the map (-1 on walls and outside) and the door's y cells.
    """
    room = np.full((62, 26), -1, dtype=np.int64)
    room[2:30, 2:24] = 0
    room[31:59, 2:24] = 1
    door = np.arange(10, 16)                         # 6 cells = 1.08 m
    room[30, door] = 0
    return room, door


def test_edge_census_matches_a_cell_by_cell_count():
    rng = np.random.default_rng(7)
    room = rng.integers(-1, 5, size=(23, 17))
    edge, open_, neighbours = edge_census(room)
    want_edge = np.zeros(5, dtype=int)
    want_open = np.zeros(5, dtype=int)
    others = [set() for _ in range(5)]
    for i in range(room.shape[0]):
        for j in range(room.shape[1]):
            a = room[i, j]
            if a < 0:
                continue
            around = []
            for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                u, v = i + di, j + dj
                inside = 0 <= u < room.shape[0] and 0 <= v < room.shape[1]
                around.append(room[u, v] if inside else -1)
            want_edge[a] += any(b != a for b in around)
            want_open[a] += any(b != a and b >= 0 for b in around)
            others[a].update(b for b in around if b != a and b >= 0)
    np.testing.assert_array_equal(edge, want_edge)
    np.testing.assert_array_equal(open_, want_open)
    np.testing.assert_array_equal(neighbours, [len(o) for o in others])


def test_a_fragment_in_a_doorway_is_split_between_the_two_rooms_at_the_wall():
    room, door = _two_rooms()
    # the merge tree's leftover: 1.6 x 1.4 m around the door, a piece of both rooms
    frag = np.zeros(room.shape, dtype=bool)
    frag[26:35, 9:17] = True
    frag &= room >= 0
    room[frag] = 2
    assert junction_fragments(room, S, 6.0, 0.45) == [2]
    out = _dissolve(room)
    assert set(np.unique(out[out >= 0])) == {0, 1}
    np.testing.assert_array_equal(out[26:30, 9:17], 0)      # west of the wall: the west room
    np.testing.assert_array_equal(out[31:35, 9:17], 1)
    assert set(out[30, door]) <= {0, 1}              # the door's cells: as far from both
    np.testing.assert_array_equal(out[room < 0], -1)


def test_a_closet_off_one_room_stays_a_room():
    room, _ = _two_rooms()
    room[2:10, 2:10] = -1                            # walls around a 1.1 x 1.1 m closet
    room[3:9, 3:9] = 2
    room[9, 5:8] = 2                                 # its door into room 0
    assert junction_fragments(room, S, 6.0, 0.45) == []
    np.testing.assert_array_equal(_dissolve(room), room)


def test_a_small_room_with_a_door_to_each_neighbour_stays_a_room():
    room = np.full((62, 26), -1, dtype=np.int64)
    room[2:25, 2:24] = 0
    room[26:37, 2:13] = 2                            # 2 x 2 m between the two rooms
    room[38:59, 2:24] = 1
    room[25, 6:9] = 2                                # a door to each side
    room[37, 6:9] = 2
    edge, open_, neighbours = edge_census(room)
    assert neighbours[2] == 2 and open_[2] < 0.45 * edge[2]
    np.testing.assert_array_equal(_dissolve(room), room)


def test_large_pieces_and_a_zero_area_limit_are_left_alone():
    room, _ = _two_rooms()
    frag = np.zeros(room.shape, dtype=bool)
    frag[18:43, 6:20] = True                         # 25 x 14 cells = 11 m2
    frag &= room >= 0
    room[frag] = 2
    assert junction_fragments(room, S, 6.0, 0.45) == []
    assert junction_fragments(room, S, 20.0, 0.45) == [2]
    np.testing.assert_array_equal(_dissolve(room, max_area=0.0), room)


def test_ids_are_renumbered_in_order_after_a_fragment_goes():
    room, _ = _two_rooms()
    room[room == 1] = 3
    frag = np.zeros(room.shape, dtype=bool)
    frag[26:35, 9:17] = True
    frag &= room >= 0
    room[frag] = 1
    out = _dissolve(room)
    assert set(np.unique(out[out >= 0])) == {0, 1}
    assert (out[room == 3] == 1).all() and (out[room == 0] == 0).all()
    assert out.dtype == np.int32


@pytest.mark.parametrize('name, value', [('fragment_open_share', 1.5),
                                         ('fragment_max_area', -1.0)])
def test_out_of_range_fragment_parameters_name_themselves(name, value):
    with pytest.raises(ValueError, match=name):
        SegmentationParams(**{name: value})


def test_a_map_of_fragments_only_is_left_as_it_is():
    room = np.full((12, 12), -1, dtype=np.int64)     # four 0.8 m squares meeting in a cross
    room[1:6, 1:6] = 0
    room[1:6, 6:11] = 1
    room[6:11, 1:6] = 2
    room[6:11, 6:11] = 3
    assert junction_fragments(room, S, 6.0, 0.45) == [0, 1, 2, 3]
    np.testing.assert_array_equal(_dissolve(room), room)     # no room to give them to
