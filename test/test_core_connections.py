"""Room connections: by hand, against brute force, and at the doors of simulated buildings."""

import numpy as np
import pytest

from room_segmentation.core import segment_rooms
from room_segmentation.core.connections import free_height_map, room_connections
from room_segmentation.simulation import simulate, two_room_layout


def test_two_doors_between_two_rooms_by_hand():
    # 0.2 m cells from (10, 20); the wall is column 5; room 0 reaches 3 cells into it (a door
    # 0.6 m wide), room 1 one cell (0.2 m)
    room_map = np.full((12, 8), -1)
    room_map[0:5, :] = 0
    room_map[6:12, :] = 1
    room_map[5, 2:5] = 0
    room_map[5, 6] = 1
    wide, narrow = sorted(room_connections(room_map, np.array([10.0, 20.0]), 0.2),
                          key=lambda c: -c.width_m)
    assert wide.rooms == narrow.rooms == (0, 1)
    assert wide.width_m == pytest.approx(0.6) and narrow.width_m == pytest.approx(0.2)
    np.testing.assert_allclose(wide.centre_xy, [10.0 + 6 * 0.2, 20.0 + 3.5 * 0.2])
    np.testing.assert_allclose(narrow.centre_xy, [10.0 + 5 * 0.2, 20.0 + 6.5 * 0.2])
    # an L-shaped contact: its width is its diagonal, plus a cell
    room_map = np.full((6, 6), -1)
    room_map[:3, :3] = 0
    room_map[3, :4] = 1
    room_map[:3, 3] = 1
    (ell,) = room_connections(room_map, np.zeros(2), 1.0)
    assert ell.width_m == pytest.approx(np.hypot(2.5, 2.5) + 1.0)
    assert room_connections(np.full((3, 3), -1), np.zeros(2), 1.0) == []


def test_rooms_that_touch_only_over_a_wall_are_not_connected():
    # two rooms of 0.5 m voxels: floor, 2 m of room, ceiling, and a free layer above it all
    # (the free space over a lower ceiling); a wall at column 3 up to the ceiling, with a
    # door at row 1
    occupied = np.zeros((7, 3, 7), dtype=bool)
    occupied[:, :, 0] = occupied[:, :, 5] = True       # floor and ceiling
    occupied[3, :, :6] = True                          # the wall
    occupied[3, 1, 1:5] = False                        # the door
    occupied[6, 0, 0] = False                          # no floor seen: inside a cupboard
    heights = free_height_map(occupied, 0.5)
    np.testing.assert_allclose(heights[3], [0.5, 2.0, 0.5])
    np.testing.assert_allclose(heights[0], [2.0, 2.0, 2.0])
    np.testing.assert_allclose(heights[6], [0.5, 2.0, 2.0])   # its 2.5 m stand on nothing
    room_map = np.zeros((7, 3), dtype=np.int64)        # the wall's stacks are in a room
    room_map[3:] = 1
    every = room_connections(room_map, np.zeros(2), 0.5)
    assert [c.width_m for c in every] == [1.5]             # the whole wall
    (door,) = room_connections(room_map, np.zeros(2), 0.5, passable=heights >= 1.4)
    assert door.width_m == 0.5 and door.centre_xy.tolist() == [1.5, 0.75]


def _stretch_count(room_map, a, b) -> int:
    """Brute force: contact edges of rooms a and b, joined when they share a corner."""
    edges = []
    nx, ny = room_map.shape
    for i in range(nx):
        for j in range(ny):
            for di, dj in ((1, 0), (0, 1)):
                if i + di < nx and j + dj < ny and \
                        {room_map[i, j], room_map[i + di, j + dj]} == {a, b}:
                    if di:
                        edges.append({(i + 1, j), (i + 1, j + 1)})
                    else:
                        edges.append({(i, j + 1), (i + 1, j + 1)})
    groups: list[set] = []
    for corners in edges:
        joined = [g for g in groups if g & corners]
        for g in joined:
            groups.remove(g)
            corners = corners | g
        groups.append(corners)
    return len(groups)


@pytest.mark.parametrize('seed', range(4))
def test_connections_against_brute_force(seed):
    rng = np.random.default_rng(seed)
    for _ in range(15):
        room_map = rng.integers(-1, 4, tuple(int(v) for v in rng.integers(2, 14, 2)))
        found = room_connections(room_map, np.zeros(2), 1.0)
        pairs = {c.rooms for c in found}
        nx, ny = room_map.shape
        truth = set()
        for i in range(nx):
            for j in range(ny):
                for di, dj in ((1, 0), (0, 1)):
                    if i + di < nx and j + dj < ny:
                        a, b = room_map[i, j], room_map[i + di, j + dj]
                        if a >= 0 and b >= 0 and a != b:
                            truth.add((min(a, b), max(a, b)))
        assert pairs == truth
        for a, b in truth:
            mine = [c for c in found if c.rooms == (a, b)]
            assert len(mine) == _stretch_count(room_map, a, b)
            for c in mine:                        # inside the map, at least one cell wide
                assert c.width_m >= 1.0
                assert (0 <= c.centre_xy).all() and (c.centre_xy <= room_map.shape).all()


def test_the_door_of_a_simulated_building_is_its_connection():
    layout = two_room_layout()
    (door,) = [o for o in layout.openings if o.kind == 'door']
    scan = simulate(layout, seed=2, n_points=150_000)
    seg = segment_rooms(scan.points)
    assert seg.n_rooms == 2
    wide = [c for c in seg.connections if c.width_m >= 0.45]
    assert len(wide) == 1
    (c,) = wide
    assert np.hypot(*(c.centre_xy - layout.to_world(door.centre[None])[0])) < 0.3
    assert 0.5 <= c.width_m <= 1.3                  # a 0.9 m door, give or take a cell
    centre = seg.connection_centre(c)
    assert centre[2] == pytest.approx(0.0, abs=0.03)        # the rooms' floor: z = 0
