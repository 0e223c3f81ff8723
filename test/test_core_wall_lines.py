"""Rooms split along wall lines (core/wall_lines.py): chains and splits on hand-built maps."""

import numpy as np

from room_segmentation.core.wall_lines import (
    chain_contact,
    split_along_wall_lines,
    wall_chains,
    wall_columns,
)

S = 0.18                                            # voxel size [m]
AXES = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # dom1, dom2


def _split(room, walls):
    chains = wall_chains(walls, AXES, S, 1.0, 3.0)
    return split_along_wall_lines(room, walls, chains, S, 0.5, 1.0, 0.6, 0.6, 4.0)


def _two_rooms(*wall_runs: slice):
    """Two 6 x 7 m rooms side by side, labelled as one room (the growth spilled across).

    A 2-cell wall at x = 33..34 runs over ``wall_runs`` (y cells); the rest of the line is
    open.
    """
    room = np.full((70, 41), -1, dtype=np.int64)
    walls = np.zeros(room.shape, dtype=bool)
    room[1:69, 1:40] = 0
    for run in wall_runs:
        walls[33:35, run] = True
    room[walls] = -1
    return room, walls


def test_wall_columns_are_stacks_with_a_tall_busy_run():
    busy = np.zeros((3, 1, 20), dtype=bool)
    busy[0, 0, :] = True                            # a wall, floor to ceiling
    busy[1, 0, [0, 19]] = True                      # floor and ceiling only
    busy[2, 0, 0:5] = True                          # a desk, 0.9 m
    assert wall_columns(busy, S, 1.0)[:, 0].tolist() == [True, False, False]


def test_collinear_wall_runs_chain_across_gaps_up_to_the_limit():
    walls = np.zeros((80, 20), dtype=bool)
    walls[0:12, 10] = True                          # 2.2 m of wall
    walls[23:35, 11] = True                         # 2 m gap, and one cell higher (a SLAM map)
    walls[60:72, 10] = True                         # 4.5 m farther: another chain
    walls[76:79, 10] = True                         # 0.5 m: no chain of its own
    chains = [c for c in wall_chains(walls, AXES, S, 1.0, 3.0)
              if abs(c.normal[1]) > 0.9 and c.offset in (10.0, 11.0)]
    # the chain's extent along its direction (-n_y, n_x) = (-1, 0): x cells, negated
    spans = sorted({(round(-c.stop), round(-c.start)) for c in chains})
    assert spans == [(0, 34), (60, 71)]


def test_room_on_both_sides_of_a_wall_with_a_wide_opening_is_split():
    room, walls = _two_rooms(slice(1, 14), slice(28, 40))   # a 2.5 m opening in a 7 m wall
    chains = [c for c in wall_chains(walls, AXES, S, 1.0, 3.0)
              if abs(c.normal[0]) > 0.9 and c.offset == 33.0]
    wall, opening = chain_contact(room, walls, chains[0], 0, 3)
    assert wall > 0 and opening > 0
    out = _split(room, walls)
    left, right = np.unique(out[2:30, 2:39]), np.unique(out[38:68, 2:39])
    assert len(left) == 1 and len(right) == 1 and left[0] != right[0]
    assert set(np.unique(out[out >= 0])) == {left[0], right[0]}
    assert (out >= 0).sum() == (room >= 0).sum()    # every cell keeps a room


def test_mostly_open_line_or_no_opening_keeps_the_room_whole():
    mostly_open, walls = _two_rooms(slice(1, 8))    # 1.3 m of wall, 5.7 m open
    assert (_split(mostly_open, walls) == mostly_open).all()
    # a partition with no opening in it: the parts meet around its end, not through it
    room = np.full((70, 40), -1, dtype=np.int64)
    room[1:69, 1:39] = 0
    walls = np.zeros(room.shape, dtype=bool)
    walls[33:35, 1:28] = True                       # 4.7 m into a 7 m deep room
    room[walls] = -1
    assert (_split(room, walls) == room).all()


def test_two_rooms_already_apart_stay_as_they_are():
    room, walls = _two_rooms(slice(1, 14), slice(28, 40))
    room[35:, :][room[35:, :] >= 0] = 1
    assert (_split(room, walls) == room).all()
