"""Wide rooms split at the saddles of their wall clearance (core/clearance.py)."""

import numpy as np
import pytest
from sklearn.metrics import adjusted_rand_score

from room_segmentation.core import SegmentationParams, segment_rooms
from room_segmentation.core.clearance import (
    MIN_WALL_EDGE_SHARE,
    clearance_seeds,
    split_at_clearance_saddles,
    wall_clearance,
    wall_edge_share,
)
from room_segmentation.simulation import simulate
from room_segmentation.simulation.layout import Ceiling, Layout, Room

S = 0.18                                             # voxel size [m]


def _split(room, walls, ratio=0.6):
    return split_at_clearance_saddles(room, walls, S, ratio, 1.5, 0.25, 4.0)


def _wide_pair(opening_cells: int, rooms_label=(0, 0)):
    """Two 7 x 7 m rooms side by side along x, one wall between them with a centred opening.

    Returns the room map (both rooms labelled ``rooms_label``, -1 on the walls and outside),
    the wall stacks and the x cell of the dividing wall.
    """
    n = 39                                           # 7 m in cells
    room = np.full((2 * n + 5, n + 4), -1, dtype=np.int64)
    walls = np.zeros(room.shape, dtype=bool)
    walls[[1, -2], 1:-1] = True
    walls[1:-1, [1, -2]] = True
    mid = n + 2
    walls[mid, 1:-1] = True
    lo = (room.shape[1] - opening_cells) // 2
    walls[mid, lo:lo + opening_cells] = False
    inner = np.zeros(room.shape, dtype=bool)
    inner[2:-2, 2:-2] = True
    inner &= ~walls
    room[inner & (np.arange(room.shape[0])[:, None] < mid)] = rooms_label[0]
    room[inner & (np.arange(room.shape[0])[:, None] >= mid)] = rooms_label[1]
    return room, walls, mid


def test_wall_clearance_is_the_distance_to_walls_and_to_large_outside_areas():
    room = np.zeros((30, 20), dtype=np.int64)
    room[:, :2] = -1                                 # outside along the west border
    room[10:12, 10:12] = -1                          # a 4-cell hole: a cupboard's floor
    room[20:28, 5:15] = -1                           # an 80-cell hole: more than hole_area
    walls = np.zeros(room.shape, dtype=bool)
    walls[5, 5] = True                               # a pillar inside the room
    clear = wall_clearance(room, walls, S, hole_area=10 * S ** 2)
    obstacle = np.zeros(room.shape, dtype=bool)
    obstacle[:, :2] = True
    obstacle[20:28, 5:15] = True
    obstacle[5, 5] = True
    oi, oj = np.nonzero(obstacle)
    for i, j in [(0, 19), (11, 11), (15, 10), (5, 7), (29, 19), (24, 17)]:
        expected = 0.0 if obstacle[i, j] else S * np.hypot(oi - i, oj - j).min()
        assert clear[i, j] == pytest.approx(expected)
    assert clear[10, 10] > 0                         # the small hole is no obstacle


def test_two_wide_rooms_through_a_wide_opening_are_split_at_the_wall():
    room, walls, mid = _wide_pair(opening_cells=19)  # a 3.4 m opening in a 7 m wall
    out = _split(room, walls)
    west, east = out[:mid][room[:mid] >= 0], out[mid + 1:][room[mid + 1:] >= 0]
    assert len(np.unique(out[out >= 0])) == 2
    assert np.mean(west == np.bincount(west).argmax()) > 0.97
    assert np.mean(east == np.bincount(east).argmax()) > 0.97
    assert set(np.unique(out[out >= 0])) == {0, 1}   # the larger part keeps the id, one new
    # off, the room stays as it is
    np.testing.assert_array_equal(_split(room, walls, ratio=0.0), room)


def test_without_walls_the_step_does_not_act():
    # the same pair with the walls undetected (a very sparse scan): the rooms' edge is not wall
    room, walls, _ = _wide_pair(opening_cells=19)
    assert wall_edge_share(room, walls) == 1.0
    none = np.zeros(room.shape, dtype=bool)
    assert wall_edge_share(room, none) == 0.0 < MIN_WALL_EDGE_SHARE
    np.testing.assert_array_equal(_split(room, none), room)
    # half of the walls: the share of edge cells within two cells (Chebyshev) of a wall
    half = walls.copy()
    half[:, : room.shape[1] // 2] = False
    wi, wj = np.nonzero(half)
    near = []
    for i, j in zip(*np.nonzero(room >= 0)):
        block = room[max(i - 1, 0):i + 2, max(j - 1, 0):j + 2]
        if (block < 0).any():
            near.append(np.min(np.maximum(np.abs(wi - i), np.abs(wj - j))) <= 2)
    assert wall_edge_share(room, half) == pytest.approx(np.mean(near))
    assert 0.3 < np.mean(near) < 0.7


def test_a_wall_stub_or_an_open_room_is_no_split():
    # a 6.1 m opening in a 7 m wall: the clearance hardly dips (1 room); no wall at all: 1 room
    for opening in (34, 39):
        room, walls, _ = _wide_pair(opening_cells=opening)
        np.testing.assert_array_equal(_split(room, walls), room)


def test_narrow_spaces_are_left_to_the_capped_pf():
    # a 2.5 m corridor narrowed to 0.9 m by two cupboards: peaks below pf_cap, no split here
    room = np.full((60, 18), -1, dtype=np.int64)
    room[1:-1, 2:16] = 0
    walls = room < 0
    walls[28:32, 2:7] = walls[28:32, 11:16] = True
    room[walls] = -1
    np.testing.assert_array_equal(_split(room, walls), room)


def test_other_rooms_and_ids_are_kept():
    room, walls, _ = _wide_pair(opening_cells=19, rooms_label=(3, 3))
    extra = room.copy()
    extra[0, 0] = 7                                  # another room, higher id, untouched
    out = split_at_clearance_saddles(extra, walls, S, 0.6, 1.5, 0.25, 4.0)
    assert out[0, 0] == 7
    assert set(np.unique(out[out >= 0])) == {3, 7, 8}


def test_clearance_seeds_are_disjoint_regions_above_the_saddle():
    # two cones of height 3 and 2.5 m, 3.5 m apart: they meet at a saddle of 1.0 m
    x = np.arange(80) * S
    y = np.arange(30) * S
    X, Y = np.meshgrid(x, y, indexing='ij')
    a = 3.0 - np.hypot(X - 3.0, Y - 2.7)
    b = 2.5 - np.hypot(X - 6.5, Y - 2.7)
    clear = np.clip(np.maximum(a, b), 0.0, None)
    mask = clear > 0
    seeds = clearance_seeds(clear, mask, S / 2, 0.6, 1.5, 0.25)
    assert len(seeds) == 2
    assert not (seeds[0] & seeds[1]).any()
    peaks = sorted(float(clear[s].max()) for s in seeds)
    assert peaks == pytest.approx([b.max(), a.max()], abs=1e-9)
    saddle = float(np.max(np.minimum(a, b)))
    assert all(clear[s].min() > saddle - S for s in seeds)
    # the saddle is 0.4 of the lower peak: a ratio of 0.3 asks for less, and it is one room
    assert clearance_seeds(clear, mask, S / 2, 0.3, 1.5, 0.25) == []


def _wide_building(opening: float, width=14.0, depth=7.0, height=2.7) -> Layout:
    xs = width / 2
    rooms = [Room(np.array([[0, 0], [xs, 0], [xs, depth], [0, depth]], float),
                  Ceiling(height), 'west'),
             Room(np.array([[xs, 0], [width, 0], [width, depth], [xs, depth]], float),
                  Ceiling(height), 'east')]
    layout = Layout(rooms, outline=np.array([[0, 0], [width, 0], [width, depth], [0, depth]],
                                            float), wall_thickness=0.2)
    layout.add_door(0, 1, along=0.5, width=opening, height=height)   # no lintel
    return layout


@pytest.mark.slow
def test_two_wide_rooms_joined_wider_than_a_door_are_two_rooms_end_to_end():
    # 7 x 7 m rooms through a 3.5 m floor-to-ceiling opening: one plateau of the capped PF
    scan = simulate(_wide_building(3.5), seed=0, n_points=150_000)
    inside = scan.gt_labels >= 0
    seg = segment_rooms(scan.points)
    assert seg.n_rooms == 2
    assert adjusted_rand_score(scan.gt_labels[inside], seg.labels[inside]) > 0.95
    off = segment_rooms(scan.points, SegmentationParams(clearance_saddle_ratio=0.0))
    assert off.n_rooms == 1


@pytest.mark.slow
def test_one_wide_room_stays_one():
    layout = _wide_building(3.5)
    big = Room(np.array([[0, 0], [14, 0], [14, 7], [0, 7]], float), Ceiling(2.7), 'hall')
    hall = Layout([big], outline=layout.outline, wall_thickness=0.2)
    scan = simulate(hall, seed=1, n_points=150_000)
    assert segment_rooms(scan.points).n_rooms == 1
