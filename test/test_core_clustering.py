"""§3.3 clustering: histogram peaks, Eq. (2), HDBSCAN/persistence variants, merging."""

import numpy as np
import pytest
from scipy import ndimage
from scipy.stats import norm

from room_segmentation.core import SegmentationParams
from room_segmentation.core import merge_tree as _merge_tree
from room_segmentation.core.cell_graph import (
    CellFeatures,
    grow_clusters,
    merge_small_clusters,
    pair_distance,
    relabel,
)
from room_segmentation.core.cells import neighbour_pairs, symmetric_graph
from room_segmentation.core.clustering import cluster_cells, histogram_peaks
from room_segmentation.core.passages import split_dead_end_passages

S = 0.18


def test_histogram_peaks_bimodal():
    q = (np.arange(4000) + 0.5) / 4000                 # evenly spaced quantiles: no noise
    values = np.concatenate([norm.ppf(q, 1.0, 0.1), norm.ppf(q[::2], 3.0, 0.15)])
    bins = 64
    width = (values.max() - values.min()) / bins
    peaks = histogram_peaks(values, bins)
    assert len(peaks) == 2
    assert np.all(np.diff(peaks) > 0)
    np.testing.assert_allclose(peaks, [1.0, 3.0], atol=width)


def test_histogram_peaks_unimodal():
    q = (np.arange(1000) + 0.5) / 1000
    peaks = histogram_peaks(norm.ppf(q, 2.0, 0.3), 32)
    assert len(peaks) == 1 and abs(peaks[0] - 2.0) < 0.1


def test_histogram_peaks_constant_sample_has_one_peak():
    peaks = histogram_peaks(np.full(10, 0.7), 16)
    np.testing.assert_allclose(peaks, [0.7], atol=1.0 / 16)


def two_squares(n: int, gap: int) -> tuple[np.ndarray, int]:
    """Free cells (2n + 3, n + 2) of two n x n squares joined through a wall by a gap.

    Returns the mask and the first cell of the gap along y (the gap is at x = n + 1).
    """
    free = np.zeros((2 * n + 3, n + 2), dtype=bool)
    free[1:n + 1, 1:n + 1] = True
    free[n + 2:2 * n + 2, 1:n + 1] = True
    lo = (n + 2 - gap) // 2
    free[n + 1, lo:lo + gap] = True
    return free, lo


def mask_features(free: np.ndarray, nz: int | None = None) -> CellFeatures:
    """CellFeatures of the free cells of a 2D mask; the PF is the 2D distance [m] to the walls.

    With ``nz``, also a 3D busy grid of ``nz`` layers (floor, ceiling, walls up to the ceiling)
    and every cell's top free voxel just under the ceiling, for the line-of-sight test.
    """
    cells = np.argwhere(free)
    pf = ndimage.distance_transform_edt(free, sampling=S)[free]
    extra = {}
    if nz is not None:
        busy = np.ones(free.shape + (nz,), dtype=bool)
        busy[free, 1:nz - 1] = False
        extra = {'top_z': np.full(len(cells), nz - 2), 'busy': busy}
    return CellFeatures(cells=cells, xy=(cells + 0.5) * S, pf=pf,
                        superpixel=np.arange(len(cells)), visibility=None, **extra)


def two_room_features(n=20, door=5, visibility=False):
    """Cells of two n x n rooms side by side, joined through the dividing wall by a door.

    The PF map is the 2D distance [m] to the nearest non-interior cell (walls).

    Returns
    -------
    feat : CellFeatures
    room : (C,) int ndarray
        0 left room, 1 right room, -1 the door cells.
    """
    free, _ = two_squares(n, door)
    pf = ndimage.distance_transform_edt(free, sampling=S)
    cells = np.argwhere(free)
    room = np.where(cells[:, 0] <= n, 0, 1)
    room[cells[:, 0] == n + 1] = -1
    vis = None
    superpixel = np.arange(len(cells))
    if visibility:
        # 2D line of sight from every cell centre to every 7th cell, sampled every half cell
        p = cells + 0.5
        d = p[None, ::7, :] - p[:, None, :]
        t = np.linspace(0, 1, 2 * (2 * n + 3))[None, None, :, None]
        samples = np.floor(p[:, None, None, :] + t * d[:, :, None, :]).astype(int)
        vis = free[samples[..., 0], samples[..., 1]].all(axis=2)
    return CellFeatures(cells=cells, xy=(cells + 0.5) * S, pf=pf[free],
                        superpixel=superpixel, visibility=vis), room


def assert_split_at_the_door(labels, room):
    assert len(np.unique(labels)) == 2, np.unique(labels, return_counts=True)
    a, b = labels[room == 0], labels[room == 1]
    assert (a == a[0]).all() and (b == b[0]).all() and a[0] != b[0]


@pytest.mark.parametrize('visibility', [False, True])
def test_cluster_cells_persistence_two_rooms_split_at_the_door(visibility):
    feat, room = two_room_features(visibility=visibility)
    labels = cluster_cells(feat, SegmentationParams(clustering='persistence'))
    assert_split_at_the_door(labels, room)


@pytest.mark.parametrize('visibility', [False, True])
def test_cluster_cells_paper_two_rooms_split_at_the_door(visibility):
    feat, room = two_room_features(visibility=visibility)
    labels = cluster_cells(feat, SegmentationParams(clustering='paper'))
    assert_split_at_the_door(labels, room)


@pytest.mark.parametrize('clustering', ['paper', 'persistence'])
def test_cluster_cells_one_room_is_one_cluster(clustering):
    free = np.zeros((22, 16), dtype=bool)
    free[1:21, 1:15] = True
    feat = mask_features(free)
    labels = cluster_cells(feat, SegmentationParams(clustering=clustering))
    np.testing.assert_array_equal(labels, 0)


@pytest.mark.parametrize('clustering', ['paper', 'persistence'])
def test_cluster_cells_separate_islands_are_separate_rooms(clustering):
    free = np.zeros((30, 14), dtype=bool)
    free[1:13, 1:13] = True
    free[16:29, 1:13] = True
    feat = mask_features(free)
    labels = cluster_cells(feat, SegmentationParams(clustering=clustering))
    room = (feat.cells[:, 0] > 14).astype(int)
    assert_split_at_the_door(labels, room)


def test_pair_distance_eq2_hand_example():
    cells = np.array([[0, 0], [3, 4], [0, 1]])
    vis = np.array([[1, 1, 0, 0], [1, 0, 1, 0]], dtype=bool)
    feat = CellFeatures(cells=cells, xy=cells * 1.0, pf=np.array([0.5, 1.5, 0.25]),
                        superpixel=np.array([0, 1, 0]), visibility=vis)
    p = SegmentationParams()
    d = pair_distance(feat, np.array([0, 0]), np.array([1, 2]), p)
    # (0,1): 0.3 * D_vis(2 / 4) + 0.6 * 5 m + 0.1 * 1.0 m; (0,2): same superpixel, D_vis = 0
    np.testing.assert_allclose(d, [0.3 * 0.5 + 0.6 * 5.0 + 0.1 * 1.0, 0.6 * 1.0 + 0.1 * 0.25])
    no_vis = pair_distance(feat, np.array([0]), np.array([1]), p.replace(use_visibility=False,
                                                                        w_vis=0.0))
    np.testing.assert_allclose(no_vis, [0.6 * 5.0 + 0.1 * 1.0])


def chain_graph(n):
    cells = np.column_stack([np.arange(n), np.zeros(n, dtype=int)])
    a, b = neighbour_pairs(cells, ((1, 0),))
    return symmetric_graph(n, a, b, np.ones(len(a)))


def test_grow_clusters_along_graph_paths():
    graph = chain_graph(7)
    seeds = np.array([0, -1, -1, -1, -1, 1, -1])
    grown, dist = grow_clusters(graph, seeds)
    np.testing.assert_array_equal(grown, [0, 0, 0, 1, 1, 1, 1])   # cell 3: tie -> either
    np.testing.assert_allclose(dist, [0, 1, 2, 2, 1, 0, 1])


def test_merge_small_clusters_dissolves_into_neighbours():
    graph = chain_graph(22)
    labels = np.array([4] * 10 + [9] * 2 + [7] * 10)
    merged = merge_small_clusters(graph, labels, min_cells=3)
    np.testing.assert_array_equal(merged, [0] * 11 + [1] * 11)


def test_merge_small_clusters_chain_of_small_pieces():
    graph = chain_graph(11)
    labels = np.array([0] * 8 + [1, 1, 2])
    # the smallest piece (2) goes first, into its only neighbour 1, which is then big enough
    merged = merge_small_clusters(graph, labels, min_cells=3)
    np.testing.assert_array_equal(merged, [0] * 8 + [1] * 3)


def test_merge_small_clusters_keeps_unreachable_and_all_small():
    cells = np.array([[0, 0], [1, 0], [2, 0], [9, 9]])
    a, b = neighbour_pairs(cells)
    graph = symmetric_graph(4, a, b, np.ones(len(a)))
    np.testing.assert_array_equal(
        merge_small_clusters(graph, np.array([5, 5, 5, -1]), min_cells=2), [0, 0, 0, -1])
    # every cluster small: nothing to merge into, labels only renumbered
    np.testing.assert_array_equal(
        merge_small_clusters(graph, np.array([3, 8, 3, 1]), min_cells=5), [0, 1, 0, 2])


def test_relabel():
    np.testing.assert_array_equal(relabel(np.array([5, 5, -1, 2, 7, 2, -1])),
                                  [0, 0, -1, 1, 2, 1, -1])
    np.testing.assert_array_equal(relabel(np.array([-1, -1])), [-1, -1])
    assert relabel(np.zeros(0, dtype=int)).shape == (0,)


def test_neighbour_pairs_8_neighbourhood_once():
    cells = np.array([[i, j] for i in range(3) for j in range(3)])
    a, b = neighbour_pairs(cells)
    pairs = {frozenset((int(x), int(y))) for x, y in zip(a, b)}
    assert len(pairs) == len(a) == 20                  # 12 axis + 8 diagonal pairs in 3 x 3
    for x, y in zip(a, b):
        assert np.abs(cells[x] - cells[y]).max() == 1


def test_peaks_that_see_the_same_space_are_one_room():
    cells = np.array([[0, 0], [5, 0], [10, 0], [15, 0]])
    vis = np.zeros((4, 10), dtype=bool)
    vis[0, :6] = True
    vis[1, :5] = True           # nearly the same view as 0 -> same room
    vis[2, 6:] = True           # disjoint view -> another room
    # superpixel 3 sees nothing: no evidence, never grouped
    feat = CellFeatures(cells=cells, xy=cells * 0.18, pf=np.ones(4),
                                   superpixel=np.arange(4), visibility=vis)
    params = SegmentationParams(vis_merge_threshold=0.25)   # the D_vis merge is opt-in
    units = [(-1, k, k, k, 0) for k in range(4)]     # (seed, child, vis cell, sight cell, z)
    groups = _merge_tree._see_each_other(feat, units, params)
    assert groups[0] == groups[1]
    assert len({groups[0], groups[2], groups[3]}) == 3
    off = _merge_tree._see_each_other(feat, units[:2], params.replace(vis_merge_threshold=0.0))
    assert off.tolist() == [0, 1]


def test_shallow_peak_with_a_view_of_its_own_is_a_room():
    cells = np.array([[0, 0], [5, 0], [10, 0]])
    vis = np.zeros((3, 12), dtype=bool)
    vis[0, :4] = True            # a room
    vis[1, 4:8] = True           # a corridor: sees only itself
    vis[2, 1:4] = True           # a corner of the first room: nearly the same view
    feat = CellFeatures(cells=cells, xy=cells * 0.18, pf=np.ones(3),
                                    superpixel=np.arange(3), visibility=vis)
    index = np.arange(3).reshape(3, 1)
    reps = [(0, 0), (1, 0), (2, 0)]
    params = SegmentationParams()
    promoted = _merge_tree._distinct_views(feat, [1, 2], [0], np.array([0, 1, 2]), index,
                                           reps, params)
    assert promoted == [1]
    off = params.replace(vis_split_threshold=1.0)
    assert _merge_tree._distinct_views(feat, [1, 2], [0], np.array([0, 1, 2]), index, reps,
                                       off) == []


def test_shallow_peak_in_sight_of_a_neighbour_is_no_room():
    # the views of the test above; walls at x = 3 and x = 7 (y <= 2) hide the peaks at y = 0
    cells = np.array([[0, 0], [5, 0], [10, 0], [5, 5], [0, 5]])
    vis = np.zeros((5, 12), dtype=bool)
    vis[0, :4] = True
    vis[1, 4:8] = True
    vis[2, 1:4] = True
    busy = np.zeros((12, 8, 4), dtype=bool)
    busy[3, :3] = True
    busy[7, :3] = True
    feat = CellFeatures(cells=cells, xy=cells * 0.18, pf=np.ones(5),
                                    superpixel=np.array([0, 1, 2, 1, 0]), visibility=vis,
                                    top_z=np.ones(5, dtype=np.int64), busy=busy)
    index = np.arange(5).reshape(5, 1)
    reps = [(0, 0), (1, 0), (2, 0)]
    children = np.array([0, 1, 2])
    points = {0: [(0, 1)], 1: [(1, 1)], 2: [(2, 1)]}
    promoted = _merge_tree._distinct_views(feat, [1, 2], [0], children, index, reps,
                                           SegmentationParams(), points.get)
    assert promoted == [1]                      # hidden from both: a space of its own
    # a room already seeded inside child 1 stands at (5, 5), in plain sight of child 0's (0, 5)
    points = {0: [(0, 1), (4, 1)], 1: [(1, 1), (3, 1)], 2: [(2, 1)]}
    assert _merge_tree._distinct_views(feat, [1, 2], [0], children, index, reps,
                                       SegmentationParams(), points.get) == []


def narrowed_space_features(lintel: bool, n=16, gap=5, nz=12):
    """Two n x n halves of one space, joined through a full-height partition by a gap.

    A 3D busy grid with floor, ceiling and walls; the gap in the partition is free up to the
    ceiling, or, with ``lintel``, has a wall above 2/3 of the height (a doorway).

    Returns
    -------
    feat : CellFeatures
    half : (C,) int ndarray
        0 left half, 1 right half, -1 the gap cells.
    """
    free2d, lo = two_squares(n, gap)
    busy = np.ones(free2d.shape + (nz,), dtype=bool)
    busy[free2d, 1:nz - 1] = False
    if lintel:
        busy[n + 1, lo:lo + gap, 2 * nz // 3:] = True
    pf = ndimage.distance_transform_edt(free2d, sampling=S)
    cells = np.argwhere(free2d)
    top_z = np.full(len(cells), nz - 2)
    if lintel:
        top_z[cells[:, 0] == n + 1] = 2 * nz // 3 - 1
    half = np.where(cells[:, 0] <= n, 0, 1)
    half[cells[:, 0] == n + 1] = -1
    feat = CellFeatures(cells=cells, xy=(cells + 0.5) * S, pf=pf[free2d],
                        superpixel=np.arange(len(cells)), visibility=None, top_z=top_z,
                        busy=busy)
    return feat, half


def test_persistence_halves_in_plain_sight_are_one_room():
    # a 1.26 m gap with no lintel: wider than a door, so the line of sight joins the halves
    # whichever of the tied central cells is each half's most open one (at 0.9 m the narrowest
    # PF on the line, 0.36 or 0.54 m of 1.44, straddles sight_narrowing_ratio 0.3)
    feat, _ = narrowed_space_features(lintel=False, gap=7)
    labels = cluster_cells(feat, SegmentationParams())
    np.testing.assert_array_equal(labels, 0)


def test_persistence_a_lintel_makes_the_gap_a_doorway():
    feat, half = narrowed_space_features(lintel=True)
    assert_split_at_the_door(cluster_cells(feat, SegmentationParams()), half)


def test_persistence_without_sight_test_the_narrowing_splits():
    feat, half = narrowed_space_features(lintel=False, gap=7)
    labels = cluster_cells(feat, SegmentationParams(sight_test=False))
    assert_split_at_the_door(labels, half)


def test_persistence_a_wider_space_in_sight_stays_a_room():
    # a 1.8 m wide corridor opening through a 0.9 m gap onto a 5.4 m wide room, no lintel
    nz, gap = 12, 5
    free2d = np.zeros((44, 32), dtype=bool)
    free2d[1:13, 11:21] = True                 # the corridor end, 12 x 10 cells
    free2d[14:44 - 1, 1:31] = True             # the room, 29 x 30 cells
    free2d[13, 16 - gap // 2:16 - gap // 2 + gap] = True
    feat = mask_features(free2d, nz)
    cells = feat.cells
    half = np.where(cells[:, 0] < 13, 0, 1)
    half[cells[:, 0] == 13] = -1
    assert_split_at_the_door(cluster_cells(feat, SegmentationParams()), half)
    # with peaks counted alike whatever their width, plain sight joins them
    joined = cluster_cells(feat, SegmentationParams(sight_peak_ratio=0.0))
    np.testing.assert_array_equal(joined, 0)


def room_with(extra: list[tuple[slice, slice]]) -> np.ndarray:
    """Free cells of a 6 x 6 m room (cells 1..33) plus the ``extra`` rectangles of cells."""
    free = np.zeros((70, 70), dtype=bool)
    free[1:34, 1:34] = True
    for box in extra:
        free[box] = True
    return free


def passage_labels(free: np.ndarray, **kw) -> tuple[np.ndarray, np.ndarray]:
    cells = np.argwhere(free)
    params = SegmentationParams(**kw)
    min_cells = int(round(params.min_room_area / S ** 2))
    labels = split_dead_end_passages(cells, np.zeros(len(cells), dtype=np.int64), S,
                                                 params.passage_width,
                                                 params.passage_min_length, min_cells)
    return cells, labels


def test_dead_end_passage_off_a_room_is_a_room_of_its_own():
    # a 0.9 m wide, 4.5 m long corridor stub leaves the room's right wall
    free = room_with([(slice(34, 59), slice(15, 20))])
    cells, labels = passage_labels(free)
    stub = cells[:, 0] >= 37     # (the opening keeps a disk radius of its mouth in the room)
    assert len(np.unique(labels)) == 2
    assert len(np.unique(labels[stub])) == 1 and labels[stub][0] != labels[cells[:, 0] < 20][0]
    # the paper's variant and passage_width=0 leave it in the room
    assert len(np.unique(passage_labels(free, passage_width=0.0)[1])) == 1


@pytest.mark.parametrize('extra', [
    [(slice(34, 40), slice(15, 20))],                           # a niche 1.1 m deep
    [(slice(34, 59), slice(5, 10)), (slice(34, 59), slice(25, 30)),
     (slice(54, 59), slice(10, 25))],                           # a loop back into the room
    [(slice(34, 59), slice(10, 30))],                           # an annex 3.6 m wide
    [(slice(34, 59), slice(15, 17))],                           # a cavity 0.36 m wide
])
def test_niches_loops_cavities_and_wide_annexes_stay_in_the_room(extra):
    _, labels = passage_labels(room_with(extra))
    np.testing.assert_array_equal(labels, 0)


def test_a_corridor_narrower_than_a_passage_stays_whole():
    free = np.zeros((60, 8), dtype=bool)
    free[1:59, 2:7] = True
    _, labels = passage_labels(free)
    np.testing.assert_array_equal(labels, 0)


def test_a_corridor_that_widens_at_one_end_stays_whole():
    free = np.zeros((60, 14), dtype=bool)
    free[1:59, 4:9] = True                      # 10.4 m x 0.9 m
    free[1:10, 1:12] = True                     # a 1.6 m x 2 m junction at its end
    _, labels = passage_labels(free)
    np.testing.assert_array_equal(labels, 0)


def test_cluster_cells_splits_the_stub_the_merge_tree_cannot_see():
    feat = mask_features(room_with([(slice(34, 59), slice(15, 20))]))
    assert len(np.unique(cluster_cells(feat, SegmentationParams()))) == 2
    assert len(np.unique(cluster_cells(feat, SegmentationParams(passage_width=0.0)))) == 1
    # the paper's variant is §3.3 as written, whatever passage_width says
    paper = SegmentationParams(clustering='paper')
    np.testing.assert_array_equal(cluster_cells(feat, paper),
                                  cluster_cells(feat, paper.replace(passage_width=0.0)))


def sight_features(busy: np.ndarray) -> CellFeatures:
    cells = np.argwhere(np.ones(busy.shape[:2], dtype=bool))
    return CellFeatures(cells=cells, xy=(cells + 0.5) * S, pf=np.ones(len(cells)),
                        superpixel=np.arange(len(cells)), visibility=None,
                        top_z=np.full(len(cells), 2), busy=busy)


def cell_at(feat: CellFeatures, i: int, j: int) -> int:
    return int(np.flatnonzero((feat.cells[:, 0] == i) & (feat.cells[:, 1] == j))[0])


def test_in_sight_from_beside_a_cupboard_but_not_through_a_hole_in_a_wall():
    busy = np.zeros((20, 9, 4), dtype=bool)
    busy[:, 0] = True                           # a row of cupboards to the ceiling at j = 0
    feat = sight_features(busy)
    a, b = (cell_at(feat, 1, 1), 2), (cell_at(feat, 18, 1), 2)
    # both points stand next to the cupboards: the beam one side of the line is blocked,
    # the beam on the open side is clear
    assert _merge_tree._in_sight(feat, [a], [b], S, 20.0).all()
    # a wall across the corridor (j = 0..8 at i = 10) with a hole one voxel wide on the line
    wall = busy.copy()
    wall[10, :, :] = True
    wall[10, 1, 1:3] = False
    assert not _merge_tree._in_sight(sight_features(wall), [a], [b], S, 20.0).any()
    # an opening three voxels wide lets a beam through
    wall[10, 1:4, 1:3] = False
    assert _merge_tree._in_sight(sight_features(wall), [a], [b], S, 20.0).all()
    # ... with no range limit by default, and none beyond a range when one is given
    assert _merge_tree._in_sight(sight_features(wall), [a], [b], S).all()
    assert not _merge_tree._in_sight(sight_features(wall), [a], [b], S, 2.0).any()


def test_persistence_joins_corridor_stretches_farther_apart_than_visibility_range():
    # a straight corridor 1.8 m wide and 72 m long, narrowed at mid-length by two cupboards
    # to the ceiling (full-height bumps in its PF), seen end to end under the ceiling
    n_len, nz = 400, 12
    free2d = np.zeros((n_len + 2, 12), dtype=bool)
    free2d[1:n_len + 1, 1:11] = True
    free2d[n_len // 2 - 2:n_len // 2 + 2, 1:3] = False
    free2d[n_len // 2 - 2:n_len // 2 + 2, 9:11] = False
    feat = mask_features(free2d, nz)
    params = SegmentationParams(saddle_ratio=0.95, min_persistence=0.1)
    np.testing.assert_array_equal(cluster_cells(feat, params), 0)
    assert len(np.unique(cluster_cells(feat, params.replace(sight_test=False)))) == 2


def corridor_born_with_a_room() -> tuple[CellFeatures, np.ndarray]:
    """A hall, a room behind it and a corridor leaving the hall without narrowing.

    The room is behind a 2 m opening under a lintel; the 1.8 m wide corridor has three side
    rooms behind 0.9 m doors. The hall and the room meet at a saddle (1.08 m) above the
    corridor's ridge (0.9 m), so the hall is seeded before the corridor joins it. Returns the
    features and the free mask.
    """
    nz = 12
    free = np.zeros((140, 45), dtype=bool)
    free[1:26, 1:31] = True                 # the room behind the hall
    free[26, 10:21] = True                  # the opening (lintel below)
    free[27:57, 1:31] = True                # the hall
    free[57:139, 11:21] = True              # the corridor
    for x0 in (66, 91, 116):
        free[x0:x0 + 20, 23:43] = True      # side rooms
        free[x0 + 8:x0 + 13, 21:23] = True  # their doors
    feat = mask_features(free, nz=nz)
    feat.busy[26, 10:21, nz - 4:nz - 1] = True
    return feat, free


def labels_image(feat: CellFeatures, labels: np.ndarray, shape) -> np.ndarray:
    image = np.full(shape, -1)
    image[feat.cells[:, 0], feat.cells[:, 1]] = labels
    return image


def test_corridor_born_with_a_seeded_hall_is_a_room_of_its_own():
    feat, free = corridor_born_with_a_room()
    image = labels_image(feat, cluster_cells(feat, SegmentationParams(remote_distance=1.0)),
                         free.shape)
    corridor = np.unique(image[62:136, 12:20])
    rooms = [np.unique(image[box]) for box in ((slice(4, 22), slice(5, 25)),
                                              (slice(32, 52), slice(5, 25)))]
    rooms += [np.unique(image[x0 + 3:x0 + 17, 26:40]) for x0 in (66, 91, 116)]
    assert len(corridor) == 1 and all(len(r) == 1 for r in rooms)
    assert len({int(corridor[0])} | {int(r[0]) for r in rooms}) == 6


def test_without_remote_space_the_corridor_goes_to_the_rooms_at_its_doors():
    feat, free = corridor_born_with_a_room()
    image = labels_image(feat, cluster_cells(feat, SegmentationParams(remote_distance=0.0)),
                         free.shape)
    side = {int(np.unique(image[x0 + 3:x0 + 17, 26:40])[0]) for x0 in (66, 91, 116)}
    assert side <= set(np.unique(image[62:136, 12:20]).tolist())


def test_remote_space_needs_evidence_to_become_a_room():
    _, free = corridor_born_with_a_room()
    feat = mask_features(free)                  # no visibility, no busy grid: no sight test
    with_remote = cluster_cells(feat, SegmentationParams(remote_distance=1.0))
    without = cluster_cells(feat, SegmentationParams(remote_distance=0.0))
    np.testing.assert_array_equal(with_remote, without)


def test_spaces_in_sight_through_a_door_wide_gap_stay_apart():
    # two wide spaces (raw PF 1.5 m) at either end of a line of cells; a wall at i = 10
    # with an opening three voxels wide lets a sight beam through at the ceiling
    busy = np.zeros((21, 9, 4), dtype=bool)
    busy[10, :, :] = True
    busy[10, 3:6, :] = False
    interior = np.ones((21, 9), dtype=bool)
    interior[6, 4] = False              # a column without interior (furniture) on the line
    cells = np.argwhere(interior)
    feat = CellFeatures(cells=cells, xy=(cells + 0.5) * S, pf=np.ones(len(cells)),
                        superpixel=np.arange(len(cells)), visibility=None,
                        top_z=np.full(len(cells), 2), busy=busy)
    a, b = cell_at(feat, 2, 4), cell_at(feat, 18, 4)
    units = [(-1, 0, a, a, 2), (-1, 1, b, b, 2)]
    params = SegmentationParams()
    raw = np.full(len(cells), 1.5)
    gap = cells[:, 0] == 10
    raw[gap] = 0.3                      # a door-wide gap: the line narrows to a fifth
    i, j = np.array([0]), np.array([1])
    assert not _merge_tree._close_pairs(feat, units, i, j, params, raw).any()
    assert _merge_tree._close_pairs(feat, units, i, j, params.replace(sight_narrowing_ratio=0.0),
                                    raw).all()
    # a corridor narrowed by cupboards to 0.6 of its width is one space
    raw[gap] = 0.9
    assert _merge_tree._close_pairs(feat, units, i, j, params, raw).all()
    # the narrowest interior cell on each line (the column without interior is left out)
    raw[cell_at(feat, 5, 4)] = 0.7
    narrowest = _merge_tree._narrowest_between(feat, raw, np.array([a, a, a]),
                                               np.array([b, a, cell_at(feat, 7, 4)]))
    np.testing.assert_allclose(narrowest, [0.7, 1.5, 0.7])


def test_first_maximum_position_breaks_ties_by_c_order_like_brute_force():
    from room_segmentation.core.merge_tree import first_maximum_positions

    rng = np.random.default_rng(5)
    image = rng.integers(0, 4, size=(30, 40)).astype(np.float64) * 0.18   # many ties
    lab, n = ndimage.label(image >= 0.36)
    got = first_maximum_positions(image, lab, ndimage.maximum(image, lab, np.arange(1, n + 1)))
    for c in range(1, n + 1):
        cells = np.argwhere(lab == c)                     # C order
        values = image[lab == c]
        assert got[c - 1] == tuple(cells[np.flatnonzero(values == values.max())[0]])


def test_in_sight_under_a_ceiling_a_layer_lower_but_not_under_a_lintel():
    busy = np.zeros((30, 9, 8), dtype=bool)
    busy[:, :, 0] = True                        # floor
    busy[:, :, 7] = True                        # ceiling at layer 7 ...
    busy[8:22, :, 6] = True                     # ... that falls in layer 6 in the middle
    feat = sight_features(busy)
    a, b = (cell_at(feat, 2, 4), 6), (cell_at(feat, 27, 4), 6)
    # the points' layer (6) lies in the ceiling between them: the beam at 5 and 4 is clear
    assert _merge_tree._in_sight(feat, [a], [b], S).all()
    # a lintel two layers deep across the corridor stops it
    lintel = busy.copy()
    lintel[4, :, 5:7] = True
    assert not _merge_tree._in_sight(sight_features(lintel), [a], [b], S).any()
    # so does a wall of cupboards a layer short of the ceiling, and a closed wall
    cupboards = busy.copy()
    cupboards[24, :, :6] = True
    assert not _merge_tree._in_sight(sight_features(cupboards), [a], [b], S).any()
