"""§3.4 back to 3D: stack labels, roofed floor, busy voxels by a 10-nearest vote, points."""

import heapq

import numpy as np

from room_segmentation.core.labeling import (
    _majority,
    extend_under_roof,
    label_busy_voxels,
    label_points,
    label_stacks,
    roofed_columns,
)


def test_label_stacks_propagates_down_interior_voxels_only():
    room_map = np.array([[0, -1], [2, 1]])
    interior = np.zeros((2, 2, 3), dtype=bool)
    interior[0, 0, 1:] = True
    interior[1, 1, :] = True
    interior[0, 1, 0] = True                      # interior but in no room
    out = label_stacks(room_map, interior)
    assert out.dtype == np.int32
    want = np.full((2, 2, 3), -1)
    want[0, 0, 1:] = 0
    want[1, 1, :] = 1
    np.testing.assert_array_equal(out, want)


def test_busy_voxel_takes_the_majority_of_its_10_nearest_labelled_voxels():
    # a wall voxel at (5, 5, 0); 6 voxels of room 1 at distance 1..sqrt(2), 4 of room 0 at
    # distance 1..sqrt(2), and many room-0 voxels farther away that must not vote
    labels = np.full((11, 11, 1), -1, dtype=np.int32)
    near = [(4, 5), (6, 5), (5, 4), (5, 6), (4, 4), (6, 6), (4, 6), (6, 4)]
    for n, (i, j) in enumerate(near):
        labels[i, j, 0] = 1 if n in (0, 1, 2, 4, 5, 6) else 0
    labels[5, 3, 0] = labels[7, 5, 0] = 0         # distance 2: the 9th and 10th neighbours
    labels[0:2, :, 0] = 0                          # far away: 14+ voxels of room 0
    busy = np.zeros_like(labels, dtype=bool)
    busy[5, 5, 0] = True
    out = label_busy_voxels(labels, busy, 0.18, k=10, max_distance=3.0)
    # votes among the 10 nearest: room 1 x 6, room 0 x 4
    assert out[5, 5, 0] == 1
    np.testing.assert_array_equal(out[~busy], labels[~busy])
    # with k = 20 the far room-0 voxels join the vote and win
    assert label_busy_voxels(labels, busy, 0.18, k=20, max_distance=3.0)[5, 5, 0] == 0


def test_busy_voxel_vote_brute_force_random():
    rng = np.random.default_rng(6)
    shape = (8, 7, 5)
    labels = np.where(rng.random(shape) < 0.3, rng.integers(0, 3, shape), -1).astype(np.int32)
    busy = (labels < 0) & (rng.random(shape) < 0.3)
    s, k, max_d = 0.25, 5, 0.6                    # 2.4 voxels: no voxel distance equals it
    out = label_busy_voxels(labels, busy, s, k, max_d)
    lab_idx = np.argwhere(labels >= 0)
    checked = 0
    for v in np.argwhere(busy):
        d = np.linalg.norm(lab_idx - v, axis=1) * s
        order = np.argsort(d, kind='stable')
        order = order[d[order] <= max_d]
        if len(order) == 0:
            assert out[tuple(v)] == -1
            continue
        if len(order) > k and np.isclose(d[order[k - 1]], d[order[k]]):
            continue                               # the k nearest are ambiguous
        votes = np.bincount(labels[tuple(lab_idx[order[:k]].T)], minlength=3)
        assert out[tuple(v)] == np.argmax(votes), tuple(v)   # ties: smallest id
        checked += 1
    assert checked > 20


def test_far_busy_voxels_stay_unlabelled():
    labels = np.full((20, 1, 1), -1, dtype=np.int32)
    labels[:3] = 4
    busy = np.zeros((20, 1, 1), dtype=bool)
    busy[5] = busy[6] = busy[19] = True           # 3, 4 and 17 voxels from the last labelled
    out = label_busy_voxels(labels, busy, 0.2, k=10, max_distance=0.6)
    assert out[5, 0, 0] == 4                       # 0.6 m: within max_distance
    assert out[6, 0, 0] == -1 and out[19, 0, 0] == -1


def test_no_labelled_voxels_leaves_everything_unlabelled():
    labels = np.full((3, 3, 3), -1, dtype=np.int32)
    busy = np.ones((3, 3, 3), dtype=bool)
    np.testing.assert_array_equal(label_busy_voxels(labels, busy, 0.18, 10, 0.6), -1)


def test_majority_ties_go_to_the_smallest_id():
    rows = np.array([[3, 1, 3, 1, -1], [2, 2, 0, -1, -1], [-1, -1, -1, -1, -1], [7, 7, 7, 5, 5]])
    np.testing.assert_array_equal(_majority(rows), [1, 2, -1, 7])


def test_labels_return_to_points_in_input_order():
    voxel_labels = np.arange(24, dtype=np.int32).reshape(2, 3, 4) - 1   # -1, 0, 1, ...
    point_voxel = np.array([23, 0, 5, 5, 17, 1])
    out = label_points(voxel_labels, point_voxel)
    assert out.dtype == np.int32
    np.testing.assert_array_equal(out, [22, -1, 4, 4, 16, 0])


def test_roofed_columns_need_a_roof_with_headroom_between_busy_voxels():
    busy = np.zeros((5, 1, 12), dtype=bool)       # 0.2 m voxels, 2.4 m high
    busy[0, 0, [0, 11]] = True                    # floor and ceiling: 2.0 m free between
    busy[1, 0, 0] = True                          # ground outside: nothing above it
    busy[2, 0, :] = True                          # a wall
    busy[3, 0, [0, 3, 11]] = True                 # floor, a table top, the ceiling: 1.8 m
    busy[4, 0, [0, 5]] = True                     # floor and a shelf 0.8 m above it
    np.testing.assert_array_equal(roofed_columns(busy, 0.2, 1.0)[:, 0],
                                  [True, False, False, True, False])
    np.testing.assert_array_equal(roofed_columns(busy, 0.2, 0.8)[:, 0],
                                  [True, False, False, True, True])


def test_sparsely_sampled_floor_and_ceiling_roof_their_columns_with_a_neighbourhood():
    # 0.2 m voxels, 2.4 m high. A room x 1-10 whose stacks hold a floor hit or a ceiling hit,
    # alternately (a far, sparse stretch of a scan), walls at x = 0 and x = 11, the ground
    # outside at x 12-15.
    busy = np.zeros((16, 3, 12), dtype=bool)
    busy[[0, 11], :, :] = True
    busy[1:11:2, :, 0] = True                     # floor hits
    busy[2:11:2, :, 11] = True                    # ceiling hits
    busy[12:, :, 0] = True                        # ground outside
    own = roofed_columns(busy, 0.2, 1.0)
    assert not own.any()                          # no stack holds both
    near = roofed_columns(busy, 0.2, 1.0, neighbourhood=0.2)
    np.testing.assert_array_equal(near[:, 1], [False] + [True] * 10 + [False, True] + [False] * 3)
    # the walls stay unroofed, and so does the ground beyond the stack next to the wall
    assert not near[[0, 11, 13, 14, 15]].any()
    # a window of less than one voxel is the stack alone
    np.testing.assert_array_equal(roofed_columns(busy, 0.2, 1.0, neighbourhood=0.05), own)


def test_roofed_floor_takes_the_nearest_room_within_reach_and_not_through_walls():
    # 0.1 m cells. Room 0 (x 0-9) and room 1 (x 21-30) are labelled; between them the roofed
    # floor x 10-20 with a wall at x = 15 that has a door at y 0-1; a roofed strip at x 10-14
    # beyond room 0's interior; y >= 8 of that strip is not roofed (a window to the outside).
    room_map = np.full((31, 10), -1, dtype=np.int32)
    room_map[:10] = 0
    room_map[21:] = 1
    roofed = np.zeros((31, 10), dtype=bool)
    roofed[10:21, :8] = True
    roofed[15, 2:] = False                        # the wall
    out = extend_under_roof(room_map, roofed, 0.1, reach=0.45)
    np.testing.assert_array_equal(out[:10], 0)    # labelled cells keep their labels
    np.testing.assert_array_equal(out[21:], 1)
    assert (out[10:14, :8] == 0).all()            # within 0.45 m of room 0
    assert (out[17:21, :8] == 1).all()            # within 0.45 m of room 1
    assert (out[14, :8] == -1).all() and (out[16, :8] == -1).all()   # beyond reach
    assert (out[10:21, 8:] == -1).all()           # not roofed
    assert (out[15] == -1).all()                  # door beyond reach, wall not roofed
    # with a long reach each side of the wall goes to its own room; the door column lies
    # 0.6 m from both along the floor
    far = extend_under_roof(room_map, roofed, 0.1, reach=5.0)
    assert (far[10:15, :8] == 0).all() and (far[16:21, :8] == 1).all()
    assert far[15, 0] in (0, 1) and (far[15, 2:] == -1).all()
    assert (extend_under_roof(room_map, roofed, 0.1, reach=0.0) == room_map).all()
    # roofed floor that touches no room (a gap of unroofed columns between) stays unlabelled
    island = np.zeros_like(roofed)
    island[12:14, 3:5] = True
    assert (extend_under_roof(room_map, island, 0.1, reach=5.0) == room_map).all()


def _geodesic_labels(room_map, roofed, s, reach):
    """Brute force: Dijkstra over the 8-grid from every labelled cell; ties marked -2."""
    nx, ny = room_map.shape
    best = {}
    heap = [(0.0, int(room_map[i, j]), i, j) for i, j in np.argwhere(room_map >= 0)]
    heapq.heapify(heap)
    settled = {}
    while heap:
        d, lab, i, j = heapq.heappop(heap)
        if (i, j) in settled:
            if abs(settled[(i, j)][0] - d) < 1e-9 and settled[(i, j)][1] != lab:
                best[(i, j)] = -2
            continue
        settled[(i, j)] = (d, lab)
        best.setdefault((i, j), lab)
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                a, b = i + di, j + dj
                if (di or dj) and 0 <= a < nx and 0 <= b < ny and roofed[a, b] \
                        and room_map[a, b] < 0:
                    nd = d + s * np.hypot(di, dj)
                    if nd <= reach + 1e-9:
                        heapq.heappush(heap, (nd, lab, a, b))
    out = np.full(room_map.shape, -1)
    for (i, j), lab in best.items():
        out[i, j] = lab
    return out


def test_roofed_floor_spreading_matches_brute_force_dijkstra():
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(5):
        room_map = np.full((24, 19), -1, dtype=np.int32)
        for lab in range(3):
            i, j = rng.integers(0, 20), rng.integers(0, 15)
            room_map[i:i + 4, j:j + 4] = lab
        roofed = rng.random(room_map.shape) < 0.75
        want = _geodesic_labels(room_map, roofed, 0.1, 0.55)
        got = extend_under_roof(room_map, roofed, 0.1, 0.55)
        sure = want != -2
        np.testing.assert_array_equal(got[sure], want[sure])
        assert np.isin(got[~sure], [0, 1, 2]).all()
        checked += int(((got >= 0) & (room_map < 0) & sure).sum())
    assert checked > 50
