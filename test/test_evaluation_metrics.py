"""Floor-area metrics against hand-computed small cases."""

import numpy as np
import pytest

from room_segmentation.evaluation.metrics import (
    adjusted_rand_index,
    evaluate_points,
    fill_unlabelled_by_ground_truth,
    floor_metrics,
    merge_segments_by_ground_truth,
    rasterize_labels,
    room_areas,
    sample_cell_map,
)


def _two_rooms() -> np.ndarray:
    """A 40 x 20 raster: room 0 = x < 20, room 1 = x >= 20 (400 cells each)."""
    gt = np.zeros((40, 20), dtype=np.int32)
    gt[20:] = 1
    return gt


def test_perfect_split_scores_100():
    gt = _two_rooms()
    m = floor_metrics(gt, gt + 7)                        # ids need not match
    assert (m.n_gt_rooms, m.n_pred_rooms, m.room_errors) == (2, 2, 0)
    for v in (m.precision_micro, m.precision_macro, m.recall_micro, m.recall_macro,
              m.iou_mean_gt):
        assert v == pytest.approx(100.0)
    # ceilings were not asked for: the JSON carries no empty entry for them
    assert 'ceilings' not in m.to_dict() and m.to_dict()['room_errors'] == 0


def test_merge_of_two_rooms():
    gt = _two_rooms()
    m = floor_metrics(gt, np.zeros_like(gt))
    # one segment of 800 cells, best overlap 400: precision 50; each room fully covered
    assert m.n_pred_rooms == 1
    assert m.precision_micro == pytest.approx(50.0)
    assert m.precision_macro == pytest.approx(50.0)
    assert m.recall_micro == pytest.approx(100.0)
    assert m.iou_mean_gt == pytest.approx(50.0)        # 400 / 800 for both rooms
    assert m.room_errors == 2                          # IoU 0.5 is not > 0.5
    assert m.room_error_rate == pytest.approx(100.0)


def test_split_of_one_room():
    gt = _two_rooms()
    pred = gt.copy()
    pred[30:] = 2                                      # room 1 split into 200 + 200 cells
    m = floor_metrics(gt, pred)
    assert m.n_pred_rooms == 3
    assert m.precision_micro == pytest.approx(100.0)
    # recall: room 0 -> 1, room 1 -> 200/400
    assert m.recall_micro == pytest.approx(75.0)
    assert m.recall_macro == pytest.approx(100.0 * 600 / 800)
    assert m.iou_mean_gt == pytest.approx(75.0)
    assert m.room_errors == 1
    assert m.best_iou == [1.0, 0.5]


def test_unequal_merge_macro_differs_from_micro():
    gt = np.zeros((30, 20), dtype=np.int32)             # room 0: 400 cells, room 1: 200
    gt[20:] = 1
    pred = np.zeros_like(gt)
    pred[25:] = 1                                      # segment 0: 500 cells, segment 1: 100
    m = floor_metrics(gt, pred, min_region_cells=50)
    assert m.precision_micro == pytest.approx(100.0 * (400 / 500 + 100 / 100) / 2)
    assert m.precision_macro == pytest.approx(100.0 * 500 / 600)
    assert m.recall_micro == pytest.approx(100.0 * (400 / 400 + 100 / 200) / 2)
    assert m.iou_mean_gt == pytest.approx(100.0 * (400 / 500 + 100 / 200) / 2)


def test_empty_prediction():
    gt = _two_rooms()
    m = floor_metrics(gt, np.full_like(gt, -1))
    assert (m.n_pred_rooms, m.room_errors, m.room_error_rate) == (0, 2, 100.0)
    assert m.recall_micro == 0.0 and m.precision_micro == 0.0 and m.iou_mean_gt == 0.0


def test_small_regions_are_dropped():
    gt = _two_rooms()
    gt[0:5, 0:5] = 5                                   # a 25-cell GT sliver
    pred = gt.copy()
    pred[gt == 5] = 0
    pred[39, 19] = 9                                   # a 1-cell segment
    m = floor_metrics(gt, pred)
    assert m.n_gt_rooms == 2 and m.n_pred_rooms == 2


def test_shape_mismatch_and_no_gt_are_errors():
    with pytest.raises(ValueError, match='shape'):
        floor_metrics(np.zeros((3, 3)), np.zeros((3, 4)))
    with pytest.raises(ValueError, match='no room'):
        floor_metrics(np.full((30, 30), -1), np.zeros((30, 30)))


def test_rasterize_majority_and_fill():
    xy = np.array([[0.02, 0.02], [0.03, 0.03], [0.04, 0.01], [0.16, 0.02]])
    labels = np.array([3, 3, 1, 2])
    r = rasterize_labels(xy, labels, origin=np.zeros(2), cell=0.05, shape=(6, 2),
                         vote_cell=0.1, fill_radius=0.0)
    assert r[0, 0] == 3 and r[1, 1] == 3               # same 0.1 m vote cell
    assert r[3, 0] == 2 and r[5, 0] == -1
    r = rasterize_labels(xy, labels, origin=np.zeros(2), cell=0.05, shape=(6, 2),
                         vote_cell=0.1, fill_radius=0.15)
    assert r[5, 0] == 2                                # filled from the nearest voted cell


def test_ari_ignores_points_outside_rooms():
    gt = np.array([0, 0, 1, 1, -1, -1])
    pred = np.array([5, 5, 6, 6, 5, 6])
    assert adjusted_rand_index(gt, pred) == pytest.approx(1.0)
    assert adjusted_rand_index(gt, np.array([5, 6, 5, 6, 0, 0])) < 0.0


def test_evaluate_points_on_a_dense_two_room_cloud():
    rng = np.random.default_rng(0)
    xy = rng.random((40000, 2)) * [2.0, 1.0]
    gt_pts = (xy[:, 0] >= 1.0).astype(np.int32)
    pts = np.column_stack([xy, rng.random(len(xy))])
    gt = np.zeros((40, 20), dtype=np.int32)
    gt[20:] = 1
    m = evaluate_points(pts, gt_pts, gt, np.zeros(2), 0.05, gt_labels=gt_pts)
    assert m.room_errors == 0 and m.ari == pytest.approx(1.0)
    assert m.iou_mean_gt > 95.0


def test_merge_ceiling_undoes_a_split_and_keeps_a_merge():
    gt = _two_rooms()
    split = gt.copy()
    split[30:] = 2                                     # room 1 in two pieces of 200
    m = floor_metrics(gt, merge_segments_by_ground_truth(gt, split))
    assert (m.n_pred_rooms, m.recall_micro, m.iou_mean_gt) == (2, 100.0, 100.0)
    one = np.zeros_like(gt)                            # both rooms in one segment
    m = floor_metrics(gt, merge_segments_by_ground_truth(gt, one))
    assert (m.n_pred_rooms, m.recall_micro, m.iou_mean_gt) == (1, 100.0, 50.0)


def test_merge_ceiling_cannot_move_a_boundary():
    gt = _two_rooms()
    pred = np.zeros_like(gt)
    pred[25:] = 1                                      # 100 cells of room 1 in segment 0
    pred[35:] = 2                                      # room 1's rest in two pieces
    m = floor_metrics(gt, merge_segments_by_ground_truth(gt, pred))
    assert m.recall_micro == pytest.approx(100.0 * (1 + 300 / 400) / 2)
    assert m.iou_mean_gt == pytest.approx(100.0 * (400 / 500 + 300 / 400) / 2)


def test_fill_ceiling_labels_the_unlabelled_floor_of_each_room():
    gt = _two_rooms()
    gt[:, 15:] = -1                                     # a wall strip outside every room
    pred = np.where(gt >= 0, gt, 5)
    pred[30:] = -1                                     # half of room 1 unlabelled
    filled = fill_unlabelled_by_ground_truth(gt, pred)
    assert np.all(filled[30:, 15:] == -1)             # outside the rooms: untouched
    m = floor_metrics(gt, filled)
    assert (m.recall_micro, m.iou_mean_gt) == (100.0, 100.0)
    none = np.full_like(gt, -1)                        # a room with no segment gets its own
    m = floor_metrics(gt, fill_unlabelled_by_ground_truth(gt, none))
    assert (m.n_pred_rooms, m.recall_micro, m.precision_micro) == (2, 100.0, 100.0)


def test_merge_ceiling_matches_a_brute_force_relabelling():
    rng = np.random.default_rng(3)
    for _ in range(20):
        gt = rng.integers(-1, 4, size=(12, 9))
        pred = rng.integers(-1, 6, size=(12, 9))
        got = merge_segments_by_ground_truth(gt, pred)
        for seg in np.unique(pred[pred >= 0]):
            rooms = gt[(pred == seg) & (gt >= 0)]
            cells = got[pred == seg]
            assert len(np.unique(cells)) == 1
            if len(rooms) == 0:
                assert cells[0] == seg
                continue
            ids, counts = np.unique(rooms, return_counts=True)
            same = [s for s in np.unique(pred[pred >= 0]) if s != seg]
            for other in same:
                other_rooms = gt[(pred == other) & (gt >= 0)]
                if len(other_rooms) == 0:
                    continue
                o_ids, o_counts = np.unique(other_rooms, return_counts=True)
                joined = got[pred == other][0] == cells[0]
                assert joined == (o_ids[np.argmax(o_counts)] == ids[np.argmax(counts)])
        assert np.all(got[pred < 0] == -1)
    with pytest.raises(ValueError, match='differ in shape'):
        merge_segments_by_ground_truth(np.zeros((3, 3)), np.zeros((3, 4)))


def test_sample_cell_map_matches_a_point_by_point_lookup():
    rng = np.random.default_rng(11)
    cell_map = rng.integers(-1, 5, size=(7, 5))
    map_origin, map_cell = np.array([-0.3, 0.2]), 0.18
    origin, cell, shape = np.array([-0.5, 0.0]), 0.05, (40, 30)
    got = sample_cell_map(cell_map, map_origin, map_cell, shape, origin, cell)
    for i in range(shape[0]):
        for j in range(shape[1]):
            x, y = origin + (np.array([i, j]) + 0.5) * cell
            mi, mj = int(np.floor((x - map_origin[0]) / map_cell)), \
                int(np.floor((y - map_origin[1]) / map_cell))
            inside = 0 <= mi < cell_map.shape[0] and 0 <= mj < cell_map.shape[1]
            assert got[i, j] == (cell_map[mi, mj] if inside else -1)


def test_room_areas_of_the_rooms_found():
    gt = _two_rooms()                                  # 400 cells each, 0.1 m cells: 4 m2
    pred = np.full_like(gt, -1)
    pred[2:20] = 5                                     # room 0: 360 of 400 cells, IoU 0.9
    pred[20:28] = 6                                    # room 1: 160 of 400, IoU 0.4: missed
    true, found = room_areas(gt, pred, 0.1, {5: 3.9, 6: 1.6})
    np.testing.assert_allclose(true, [4.0])
    np.testing.assert_allclose(found, [3.9])           # the reported area, not the overlap
    true, found = room_areas(gt, np.full_like(gt, -1), 0.1, {})
    assert len(true) == len(found) == 0
