"""§3.2 visibility: top free voxels, superpixels, visibility vectors and D_vis of Eq. (3)."""

from core_fixtures import two_room_grid
import numpy as np
import pytest

from room_segmentation.core import visibility as _visibility
from room_segmentation.core.visibility import (
    farthest_point_targets,
    superpixels,
    top_free_voxels,
    visibility_distance,
    visibility_vectors,
    wall_stacks,
)


def test_top_free_voxels():
    interior = np.zeros((2, 3, 5), dtype=bool)
    interior[0, 0, [1, 2, 3]] = True
    interior[0, 2, [0, 4]] = True
    interior[1, 1, 2] = True
    cells, top_z = top_free_voxels(interior)
    np.testing.assert_array_equal(cells, [[0, 0], [0, 2], [1, 1]])
    np.testing.assert_array_equal(top_z, [3, 4, 2])


def test_top_free_voxels_empty():
    cells, top_z = top_free_voxels(np.zeros((2, 2, 3), dtype=bool))
    assert cells.shape == (0, 2) and top_z.shape == (0,)


def _stack(busy_z, interior_z, nz=16):
    busy = np.zeros(nz, dtype=bool)
    interior = np.zeros(nz, dtype=bool)
    busy[list(busy_z)] = True
    interior[list(interior_z)] = True
    return busy, interior


def test_wall_stacks_are_solid_from_their_floor_up_to_the_height():
    # 0.2 m voxels; each stack is (busy layers, interior layers)
    stacks = [
        (range(0, 14), [14]),             # wall 2.8 m, interior over it: a wall stack
        (range(0, 9), [9, 10]),           # solid 1.8 m, then interior: a wall stack (>= 1.8)
        (range(0, 8), [8, 9]),            # solid 1.6 m (a low partition, a shelf): floor
        ([0, 11, 12], range(1, 11)),      # a door: floor, free, lintel: floor
        ([0, 4, 15], list(range(1, 4)) + list(range(5, 15))),    # under a table: floor
        (range(0, 14), []),               # wall without interior: no cell anyway
        ([], range(0, 10)),               # nothing busy below: not a wall
        (list(range(0, 12)), [13]),       # solid 2.4 m, one voxel free and not interior,
    ]                                     # then interior: not one solid run below it
    busy = np.zeros((len(stacks), 1, 16), dtype=bool)
    interior = np.zeros_like(busy)
    for k, (b, i) in enumerate(stacks):
        busy[k, 0], interior[k, 0] = _stack(b, i)
    got = wall_stacks(busy, interior, 0.2, 1.8)[:, 0]
    np.testing.assert_array_equal(got, [True, True, False, False, False, False, False, False])
    assert not wall_stacks(busy, interior, 0.2, 0.0).any()


def flood_fill_pieces(cells, block):
    """Brute force: 4-connected components of the cells within each block x block square."""
    key = {tuple(c): n for n, c in enumerate(cells)}
    piece = -np.ones(len(cells), dtype=int)
    count = 0
    for n in range(len(cells)):
        if piece[n] >= 0:
            continue
        piece[n] = count
        todo = [n]
        while todo:
            i, j = cells[todo.pop()]
            for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                m = key.get((i + di, j + dj))
                if m is not None and piece[m] < 0 and \
                        (i + di) // block == i // block and (j + dj) // block == j // block:
                    piece[m] = count
                    todo.append(m)
        count += 1
    return piece


@pytest.mark.parametrize('block', [1, 3, 4])
def test_superpixels_never_cross_a_wall_and_fit_in_the_block(block):
    rng = np.random.default_rng(block)
    mask = rng.random((17, 13)) < 0.8
    mask[8, :] = False                            # a wall: no interior cells along i = 8
    cells = np.argwhere(mask)
    sp = superpixels(cells, block)
    assert sp.shape == (len(cells),) and sp.min() == 0
    np.testing.assert_array_equal(np.unique(sp), np.arange(sp.max() + 1))
    for p in range(sp.max() + 1):
        members = cells[sp == p]
        assert len(np.unique(members // block, axis=0)) == 1          # inside one block
        assert (members[:, 0] < 8).all() or (members[:, 0] > 8).all()  # one side of the wall
    # exactly the 4-connected pieces of each block (same partition as a flood fill)
    want = flood_fill_pieces(cells, block)
    pairs = {(a, b) for a, b in zip(sp, want)}
    assert len(pairs) == sp.max() + 1 == want.max() + 1


def test_superpixels_split_a_diagonal_touch():
    cells = np.array([[0, 0], [1, 1]])           # 8- but not 4-connected
    assert len(set(superpixels(cells, 4))) == 2


def door_scene():
    """Two rooms x < 10 and x > 10, door at y in [4, 7), z in [1, 5)."""
    busy = two_room_grid(nx=21, ny=11, nz=8, wall_x=10, door_y=(4, 7), door_top=5)
    return busy


def test_a_target_is_seen_through_the_open_door_at_its_height():
    busy = door_scene()
    sources = np.array([[3, 5, 3]])
    targets = np.array([
        [17, 5, 3],    # straight through the door at the same height: visible
        [17, 2, 3],    # same height, the line meets the wall beside the door: hidden
        [17, 5, 6],    # higher: the line passes the wall above the door: hidden
        [7, 1, 6],     # same room: visible
        [12, 5, 2],    # just through the door, lower: visible
    ])
    vis = visibility_vectors(busy, 0.18, sources, targets, max_range=20.0)
    assert vis.shape == (1, 5) and vis.dtype == bool
    np.testing.assert_array_equal(vis[0], [True, False, False, True, True])


def test_visibility_is_blocked_by_a_closed_door_and_symmetric():
    busy = door_scene()
    closed = busy.copy()
    closed[10, :, :] = True
    vox = np.array([[3, 5, 3], [17, 5, 3], [8, 8, 2], [13, 3, 4]])
    open_vis = visibility_vectors(busy, 0.18, vox, vox, 20.0)
    closed_vis = visibility_vectors(closed, 0.18, vox, vox, 20.0)
    np.testing.assert_array_equal(open_vis, open_vis.T)
    assert open_vis[0, 1]
    room = np.array([0, 1, 0, 1])
    np.testing.assert_array_equal(closed_vis, room[:, None] == room[None, :])


def test_targets_out_of_range_are_not_visible():
    busy = door_scene()
    s = 0.18
    src, tgt = np.array([[3, 5, 3]]), np.array([[17, 5, 3]])      # 14 voxels apart
    assert visibility_vectors(busy, s, src, tgt, 14 * s + 1e-9)[0, 0]
    assert not visibility_vectors(busy, s, src, tgt, 13.9 * s)[0, 0]


def test_visibility_matches_a_fine_brute_force_march():
    rng = np.random.default_rng(8)
    busy = rng.random((9, 8, 5)) < 0.12
    free = np.argwhere(~busy)
    pick = free[rng.choice(len(free), 25, replace=False)]
    vis = visibility_vectors(busy, 0.2, pick, pick, 100.0, chunk_samples=500)
    for a in range(len(pick)):
        for b in range(len(pick)):
            p, q = pick[a] + 0.5, pick[b] + 0.5
            n = max(int(np.ceil(2 * np.linalg.norm(q - p))) - 1, 0)
            t = np.arange(1, n + 1) / (n + 1.0)
            pts = np.floor(p + t[:, None] * (q - p)).astype(int)
            assert vis[a, b] == (not busy[tuple(pts.T)].any()), (a, b)


def test_d_vis_eq3_hand_example():
    va = np.array([[1, 1, 0, 0], [0, 0, 0, 0], [1, 0, 0, 0], [1, 1, 1, 0]], dtype=bool)
    vb = np.array([[1, 0, 1, 0], [0, 0, 0, 0], [0, 0, 0, 0], [1, 1, 1, 0]], dtype=bool)
    # hamming / (|V(p)| + |V(q)|): 2 / 4, 0 (nothing seen), 1 / 1, 0 / 6
    np.testing.assert_allclose(visibility_distance(va, vb), [0.5, 0.0, 1.0, 0.0])


def test_d_vis_is_symmetric_and_in_unit_interval():
    rng = np.random.default_rng(0)
    va, vb = rng.random((50, 30)) < 0.3, rng.random((50, 30)) < 0.6
    d = visibility_distance(va, vb)
    np.testing.assert_allclose(d, visibility_distance(vb, va))
    assert (d >= 0).all() and (d <= 1).all()


def test_farthest_point_targets_spread():
    rng = np.random.default_rng(2)
    xy = rng.uniform(0.0, 10.0, size=(400, 2))
    for count in (1, 5, 20):
        chosen = farthest_point_targets(xy, count, np.random.default_rng(count))
        assert len(chosen) == count == len(set(chosen.tolist()))
        if count == 1:
            continue
        c = xy[chosen]
        pair = np.linalg.norm(c[:, None] - c[None], axis=2)
        separation = pair[np.triu_indices(count, 1)].min()
        cover = np.linalg.norm(xy[:, None] - c[None], axis=2).min(axis=1).max()
        # farthest-point sampling: no point is farther from the set than the set's spacing
        assert cover <= separation + 1e-12


def test_farthest_point_targets_second_pick_is_the_farthest_point():
    g = np.array([[i, j] for i in range(5) for j in range(5)], dtype=float)
    for seed in range(5):
        chosen = farthest_point_targets(g, 3, np.random.default_rng(seed))
        d = np.linalg.norm(g - g[chosen[0]], axis=1)
        assert d[chosen[1]] == d.max()
        d3 = np.minimum(d, np.linalg.norm(g - g[chosen[1]], axis=1))
        assert d3[chosen[2]] == d3.max()
    assert len(farthest_point_targets(g, 100, np.random.default_rng(0))) == 25


def test_top_free_voxel_stays_under_the_ceiling():
    # a low room (ceiling at z=6) next to a higher one: interior continues above the low
    # ceiling (z=7, 8); the visibility source must be the voxel under the ceiling
    interior_mask = np.zeros((2, 1, 10), dtype=bool)
    busy = np.zeros_like(interior_mask)
    busy[:, :, 0] = True
    busy[0, 0, 6] = True
    busy[1, 0, 9] = True
    interior_mask[0, 0, 1:6] = True
    interior_mask[0, 0, 7:9] = True
    interior_mask[1, 0, 1:9] = True
    cells, top = _visibility.top_free_voxels(interior_mask, busy)
    assert cells.tolist() == [[0, 0], [1, 0]]
    assert top.tolist() == [5, 8]
    # without busy: the plain highest interior voxel
    _, top_plain = _visibility.top_free_voxels(interior_mask)
    assert top_plain.tolist() == [8, 8]


def test_segments_clear_pairwise_with_a_wall_between():
    from room_segmentation.core.visibility import segments_clear

    busy = np.zeros((20, 10, 6), dtype=bool)
    busy[10, :, :4] = True                      # a wall 4 voxels high across x = 10
    starts = np.array([[2, 5, 1], [2, 5, 5], [2, 5, 1], [3, 3, 2]])
    ends = np.array([[17, 5, 1], [17, 5, 5], [8, 2, 3], [3, 3, 2]])
    # through the wall; over it; both ends on one side; a single voxel
    np.testing.assert_array_equal(segments_clear(busy, starts, ends),
                                  [False, True, True, True])
    assert segments_clear(busy, np.zeros((0, 3)), np.zeros((0, 3))).shape == (0,)
