"""Room-segmentation metrics over floor area (2D cells) and over points.

All floor-area metrics compare two label rasters on the same grid: a ground-truth raster ``gt``
(room id per cell, -1 = no room) and a predicted raster ``pred`` (segment id per cell, -1 = no
segment).  Cells are counted only inside the *evaluation domain*, by default the ground-truth
room cells (``gt >= 0``): wall, outside and unknown cells belong to no ground-truth room, and a
predicted segment is not charged for covering them.  Before any metric, ground-truth rooms and
predicted segments of at most ``min_region_cells`` cells are dropped (ipa_room_segmentation and
ROSE2 drop regions of <= 100 px at 0.05 m, i.e. 0.25 m2).

Notation: ``R_i`` the cells of ground-truth room i, ``S_j`` the cells of predicted segment j
(inside the domain), ``O_ij = |R_i & S_j|``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from ..core.result import VoxelGrid, map_value_at

IOU_CORRECT = 0.5
"""A ground-truth room is correct iff some segment has IoU > IOU_CORRECT with it."""


@dataclass
class FloorMetrics:
    """The field's metrics for one map (percentages in [0, 100]).

    Attributes
    ----------
    n_gt_rooms : int
        Ground-truth rooms after dropping small ones.
    n_pred_rooms : int
        Predicted segments (inside the domain) after dropping small ones.
    room_errors : int
        Ground-truth rooms with no segment of IoU > 0.5 (the paper's "incorrectly labelled
        rooms", Table 1, made objective).
    room_error_rate : float [%]
        ``100 * room_errors / n_gt_rooms``.
    precision_micro : float [%]
        Mean over segments j of ``max_i O_ij / |S_j|`` (ipa / ROSE2 "precision micro").
    precision_macro : float [%]
        ``sum_j max_i O_ij / sum_j |S_j|``.
    recall_micro : float [%]
        Mean over ground-truth rooms i of ``max_j O_ij / |R_i|``.
    recall_macro : float [%]
        ``sum_i max_j O_ij / sum_i |R_i|``.
    iou_mean_gt : float [%]
        Mean over ground-truth rooms i of ``max_j O_ij / |R_i | S_j|`` (ROSE2 "iou mean gt").
    ari : float or None
        Adjusted Rand index over points (see :func:`adjusted_rand_index`), if computed.
    best_iou : list of float
        Best IoU per ground-truth room, in ground-truth id order.
    ceilings : dict
        If computed (:func:`ceilings`): recall micro and IoU mean gt [%] with the segments
        merged as the ground truth would merge them, and with the unlabelled floor filled too.
    """

    n_gt_rooms: int
    n_pred_rooms: int
    room_errors: int
    room_error_rate: float
    precision_micro: float
    precision_macro: float
    recall_micro: float
    recall_macro: float
    iou_mean_gt: float
    ari: float | None = None
    best_iou: list[float] = field(default_factory=list)
    ceilings: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """Plain JSON-friendly dict; ``ceilings`` only when they were computed."""
        out = asdict(self)
        if not out['ceilings']:
            del out['ceilings']
        return out


def floor_metrics(gt: np.ndarray, pred: np.ndarray, min_region_cells: int = 100,
                  domain: np.ndarray | None = None) -> FloorMetrics:
    """Room error, precision, recall and IoU of ``pred`` against ``gt`` over floor cells.

    Parameters
    ----------
    gt : (nx, ny) int
        Ground-truth room id per cell, -1 = no room.
    pred : (nx, ny) int
        Predicted segment id per cell, -1 = no segment.
    min_region_cells : int
        Rooms and segments with at most this many cells (inside the domain) are dropped
        (100 at 0.05 m cells, as ipa_room_segmentation and ROSE2 do).
    domain : (nx, ny) bool, optional
        Cells that count; default ``gt >= 0``.

    Returns
    -------
    FloorMetrics
        With an empty prediction: recall, precision and IoU are 0 and every room is an error.
    """
    _, _, r_size, s_size, overlap = _overlaps(gt, pred, min_region_cells, domain)
    n_g, n_p = len(r_size), len(s_size)
    if n_p == 0:
        zeros = [0.0] * n_g
        return FloorMetrics(n_g, 0, n_g, 100.0, 0.0, 0.0, 0.0, 0.0, 0.0, best_iou=zeros)
    union = r_size[:, None] + s_size[None, :] - overlap
    iou = overlap / union
    best_iou = iou.max(axis=1)
    errors = int(np.sum(best_iou <= IOU_CORRECT))
    return FloorMetrics(
        n_gt_rooms=n_g, n_pred_rooms=n_p, room_errors=errors,
        room_error_rate=100.0 * errors / n_g,
        precision_micro=100.0 * float(np.mean(overlap.max(axis=0) / s_size)),
        precision_macro=100.0 * float(overlap.max(axis=0).sum() / s_size.sum()),
        recall_micro=100.0 * float(np.mean(overlap.max(axis=1) / r_size)),
        recall_macro=100.0 * float(overlap.max(axis=1).sum() / r_size.sum()),
        iou_mean_gt=100.0 * float(best_iou.mean()),
        best_iou=[round(float(v), 4) for v in best_iou])


def _overlaps(gt: np.ndarray, pred: np.ndarray, min_region_cells: int,
              domain: np.ndarray | None = None):
    """Room and segment sizes and their overlaps over the domain, small regions dropped.

    Returns
    -------
    g_ids : (G,) int, p_ids : (S,) int
        Ground-truth room and segment ids kept, increasing.
    r_size : (G,) float, s_size : (S,) float
        ``|R_i|`` and ``|S_j|`` [cells].
    overlap : (G, S) float
        ``O_ij``.
    """
    gt, pred = _same_shape(gt, pred)
    mask = (gt >= 0) if domain is None else np.asarray(domain, dtype=bool)
    g = _drop_small(np.where(mask, gt, -1).ravel(), min_region_cells)
    p = _drop_small(np.where(mask, pred, -1).ravel(), min_region_cells)
    g_ids, g_idx = np.unique(g[g >= 0], return_inverse=True)
    p_ids, p_idx = np.unique(p[p >= 0], return_inverse=True)
    n_g, n_p = len(g_ids), len(p_ids)
    if n_g == 0:
        raise ValueError('the ground truth holds no room larger than min_region_cells')
    r_size = np.bincount(g_idx, minlength=n_g).astype(np.float64)
    s_size = np.bincount(p_idx, minlength=n_p).astype(np.float64)
    both = (g >= 0) & (p >= 0)
    gi = np.searchsorted(g_ids, g[both])
    pj = np.searchsorted(p_ids, p[both])
    overlap = np.bincount(gi * max(n_p, 1) + pj, minlength=n_g * max(n_p, 1)).reshape(
        n_g, max(n_p, 1)).astype(np.float64)[:, :n_p]
    return g_ids, p_ids, r_size, s_size, overlap


def merge_segments_by_ground_truth(gt: np.ndarray, pred: np.ndarray) -> np.ndarray:
    """The predicted segments joined as the ground truth would join them.

    Every segment ``S_j`` is given to the ground-truth room holding most of its cells,
    ``argmax_i O_ij``, and all segments given to the same room become one segment. Segments
    with no ground-truth cell keep their own label. Scoring the result with
    :func:`floor_metrics` gives what a perfect merging step after the segmentation would
    reach: the loss that remains is that of segments lying across a ground-truth boundary,
    which no merge can undo (a diagnostic, not a metric of the field).

    Parameters
    ----------
    gt, pred : (nx, ny) int
        Ground-truth room and predicted segment per cell, -1 = none (as for
        :func:`floor_metrics`).

    Returns
    -------
    (nx, ny) int64
        Segment id per cell, -1 where ``pred`` is -1.
    """
    gt, pred = _same_shape(gt, pred)
    out = pred.astype(np.int64)
    both = (gt >= 0) & (pred >= 0)
    if not both.any():
        return out
    offset = int(pred.max()) + 1
    pairs, counts = np.unique(np.stack([pred[both], gt[both]]), axis=1, return_counts=True)
    best = _largest_per_group(pairs[0], counts)        # per segment, its largest overlap
    seg_ids, room_of = pairs[0, best], pairs[1, best]
    idx = np.searchsorted(seg_ids, pred)
    hit = (pred >= 0) & (seg_ids[np.minimum(idx, len(seg_ids) - 1)] == pred)
    out[hit] = offset + room_of[idx[hit]]
    return out


def fill_unlabelled_by_ground_truth(gt: np.ndarray, pred: np.ndarray) -> np.ndarray:
    """Ground-truth floor without a segment given the segment that covers most of its room.

    A cell of room ``R_i`` with ``pred == -1`` takes ``argmax_j O_ij``, or a new label of
    its own when no segment touches the room. Scoring the result with :func:`floor_metrics`
    gives what a perfect labelling of the floor the segmentation left unlabelled would
    reach (a diagnostic, not a metric of the field).

    Parameters
    ----------
    gt, pred : (nx, ny) int
        As for :func:`merge_segments_by_ground_truth`.

    Returns
    -------
    (nx, ny) int64
        ``pred`` with the unlabelled ground-truth cells filled.
    """
    gt, pred = _same_shape(gt, pred)
    out = pred.astype(np.int64)
    offset = int(max(pred.max(), -1)) + 1
    for room in np.unique(gt[(gt >= 0) & (pred < 0)]):
        cells = gt == room
        seg_ids, counts = np.unique(pred[cells & (pred >= 0)], return_counts=True)
        out[cells & (pred < 0)] = (seg_ids[np.argmax(counts)] if len(seg_ids)
                                   else offset + room)
    return out


def ceilings(gt: np.ndarray, pred: np.ndarray, min_region_cells: int = 100) -> dict:
    """Recall micro and IoU mean gt [%] that perfect merging, and merging and filling, reach.

    Parameters
    ----------
    gt, pred : (nx, ny) int
        As for :func:`floor_metrics`.
    min_region_cells : int
        As for :func:`floor_metrics`.

    Returns
    -------
    dict
        ``merge_recall``, ``merge_iou``: :func:`floor_metrics` of
        :func:`merge_segments_by_ground_truth`; ``fill_recall``, ``fill_iou``: the same after
        :func:`fill_unlabelled_by_ground_truth` of that merge. Rounded to 0.01.
    """
    joined = merge_segments_by_ground_truth(gt, pred)
    merged = floor_metrics(gt, joined, min_region_cells)
    filled = floor_metrics(gt, fill_unlabelled_by_ground_truth(gt, joined), min_region_cells)
    return {'merge_recall': round(merged.recall_micro, 2),
            'merge_iou': round(merged.iou_mean_gt, 2),
            'fill_recall': round(filled.recall_micro, 2),
            'fill_iou': round(filled.iou_mean_gt, 2)}


def sample_cell_map(cell_map: np.ndarray, map_origin: np.ndarray, map_cell: float,
                    shape: tuple[int, int], origin: np.ndarray, cell: float) -> np.ndarray:
    """A 2D label map read at the centres of the cells of another raster.

    Parameters
    ----------
    cell_map : (mx, my) or (mx, my, K) int
        Label per map cell, -1 = none (e.g. ``Segmentation.room_map``); K maps at once.
    map_origin : (2,) float [m]
        Corner of map cell (0, 0); map cell (i, j) covers x in [map_origin[0] + i*map_cell, ...).
    map_cell : float [m]
        Map cell size (e.g. the voxel size).
    shape : (nx, ny)
        Shape of the target raster.
    origin : (2,) float [m], cell : float [m]
        Corner and cell size of the target raster (e.g. the ground truth's).

    Returns
    -------
    (nx, ny) or (nx, ny, K) int32
        The map's label under each target cell centre, -1 off the map.
    """
    cell_map = np.asarray(cell_map)
    grid = VoxelGrid(np.array([map_origin[0], map_origin[1], 0.0]), float(map_cell),
                     (cell_map.shape[0], cell_map.shape[1], 1))
    ii, jj = np.meshgrid(np.arange(shape[0]), np.arange(shape[1]), indexing='ij')
    xy = np.asarray(origin, dtype=np.float64) + (np.stack([ii.ravel(), jj.ravel()], axis=1)
                                                 + 0.5) * cell
    return map_value_at(cell_map, grid, xy).reshape(tuple(shape) + cell_map.shape[2:])


def room_areas(gt: np.ndarray, pred: np.ndarray, cell: float, found_m2: dict,
               min_region_cells: int = 100) -> tuple[np.ndarray, np.ndarray]:
    """True and reported floor area [m2] of the ground-truth rooms found (IoU > 0.5).

    A room counts when some segment has IoU > ``IOU_CORRECT`` with it (as for the room error
    of :func:`floor_metrics`, over the same domain and after the same dropping of small
    regions); its reported area is that segment's entry in ``found_m2``, the area the
    segmentation gives for it (``Room.area_m2``: all its map cells, wherever they lie).

    Parameters
    ----------
    gt, pred : (nx, ny) int
        As for :func:`floor_metrics`.
    cell : float [m]
        Cell size of ``gt``.
    found_m2 : dict int -> float [m2]
        Reported area per segment id of ``pred``.
    min_region_cells : int
        As for :func:`floor_metrics`.

    Returns
    -------
    true, found : (K,) float ndarray [m2]
        One entry per room found, in increasing ground-truth id.
    """
    g_ids, p_ids, r_size, s_size, overlap = _overlaps(gt, pred, min_region_cells)
    if len(p_ids) == 0:
        return np.zeros(0), np.zeros(0)
    iou = overlap / (r_size[:, None] + s_size[None, :] - overlap)
    best = iou.argmax(axis=1)
    found = (iou[np.arange(len(g_ids)), best] > IOU_CORRECT) & np.isin(p_ids[best],
                                                                        list(found_m2))
    return (r_size[found] * cell ** 2,
            np.array([float(found_m2[int(j)]) for j in p_ids[best[found]]], dtype=np.float64))


def _largest_per_group(group: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Index of the largest count of every group : (G,) int, in increasing group order.

    ``group`` and ``counts`` are (M,) arrays; of equal counts in a group the earliest wins.
    """
    order = np.lexsort((-counts, group))
    first = np.ones(len(order), dtype=bool)
    first[1:] = group[order[1:]] != group[order[:-1]]
    return order[first]


def _same_shape(gt, pred) -> tuple[np.ndarray, np.ndarray]:
    gt, pred = np.asarray(gt), np.asarray(pred)
    if gt.shape != pred.shape:
        raise ValueError(f'gt and pred rasters differ in shape: {gt.shape} vs {pred.shape}')
    return gt, pred


def _drop_small(labels: np.ndarray, min_cells: int) -> np.ndarray:
    """Set labels whose region has <= ``min_cells`` cells to -1 (labels : (M,) int)."""
    out = labels.copy()
    valid = out >= 0
    if not valid.any():
        return out
    ids, counts = np.unique(out[valid], return_counts=True)
    small = ids[counts <= min_cells]
    out[np.isin(out, small) & valid] = -1
    return out


def adjusted_rand_index(gt_labels: np.ndarray, pred_labels: np.ndarray) -> float:
    """Adjusted Rand index over the points that lie in a ground-truth room.

    Parameters
    ----------
    gt_labels : (N,) int
        Ground-truth room per point, -1 = no room (these points are left out).
    pred_labels : (N,) int
        Predicted room per point; -1 (unlabelled) counts as one more cluster.

    Returns
    -------
    float
        ARI in [-1, 1] (sklearn.metrics.adjusted_rand_score); 1 = identical partitions.
    """
    from sklearn.metrics import adjusted_rand_score

    gt_labels = np.asarray(gt_labels)
    pred_labels = np.asarray(pred_labels)
    if gt_labels.shape != pred_labels.shape:
        raise ValueError(f'{len(gt_labels)} ground-truth labels but {len(pred_labels)} '
                         'predicted labels')
    keep = gt_labels >= 0
    if not keep.any():
        raise ValueError('no point lies in a ground-truth room')
    return float(adjusted_rand_score(gt_labels[keep], pred_labels[keep]))


def rasterize_labels(xy: np.ndarray, labels: np.ndarray, origin: np.ndarray, cell: float,
                     shape: tuple[int, int], vote_cell: float | None = 0.1,
                     fill_radius: float = 0.5) -> np.ndarray:
    """Project per-point labels to a 2D raster: the majority label of each cell's points.

    Parameters
    ----------
    xy : (N, 2) float [m]
        Point positions (z is ignored: every point of a vertical column votes).
    labels : (N,) int
        Label per point; -1 votes like any other label (an unlabelled column stays -1).
    origin : (2,) float [m]
        Corner of raster cell (0, 0); cell (i, j) covers x in [origin[0] + i*cell, ...).
    cell : float [m]
        Raster cell size (e.g. 0.05 for the ground-truth images).
    shape : (nx, ny)
    vote_cell : float [m] or None
        Votes are counted on cells of this size (coarser than ``cell`` so a sparse scan fills
        every floor cell), then read at the raster cell centres; None = ``cell``.
    fill_radius : float [m]
        Vote cells without points take the label of the nearest cell with points within this
        distance (occlusion shadows behind furniture); farther ones stay -1.

    Returns
    -------
    (nx, ny) int32
        Label per raster cell, -1 where no point votes.
    """
    from scipy import ndimage

    xy = np.asarray(xy, dtype=np.float64)
    labels = np.asarray(labels).astype(np.int64)
    origin = np.asarray(origin, dtype=np.float64)
    vc = cell if vote_cell is None else max(vote_cell, cell)
    extent = np.asarray(shape) * cell
    vshape = tuple(int(v) for v in np.ceil(extent / vc))
    ok = np.all(np.isfinite(xy), axis=1)
    ij = np.floor((xy[ok] - origin) / vc).astype(np.int64)
    lab = labels[ok]
    inside = (ij[:, 0] >= 0) & (ij[:, 0] < vshape[0]) & (ij[:, 1] >= 0) & (ij[:, 1] < vshape[1])
    ij, lab = ij[inside], lab[inside]
    votes = np.full(vshape, -1, dtype=np.int64)
    has = np.zeros(vshape, dtype=bool)
    if len(lab):
        flat = ij[:, 0] * vshape[1] + ij[:, 1]
        key_ids, key_inv = np.unique(lab, return_inverse=True)
        combo = flat * len(key_ids) + key_inv
        uniq, counts = np.unique(combo, return_counts=True)
        cell_of = uniq // len(key_ids)
        winners = _largest_per_group(cell_of, counts)
        votes.ravel()[cell_of[winners]] = key_ids[uniq[winners] % len(key_ids)]
        has.ravel()[cell_of[winners]] = True
    if fill_radius > 0 and has.any() and not has.all():
        dist, (ni, nj) = ndimage.distance_transform_edt(~has, return_indices=True)
        near = (~has) & (dist * vc <= fill_radius)
        votes[near] = votes[ni[near], nj[near]]
    ii, jj = np.meshgrid(np.arange(shape[0]), np.arange(shape[1]), indexing='ij')
    vi = np.minimum(((ii + 0.5) * cell / vc).astype(np.int64), vshape[0] - 1)
    vj = np.minimum(((jj + 0.5) * cell / vc).astype(np.int64), vshape[1] - 1)
    return votes[vi, vj].astype(np.int32)


def evaluate_points(points: np.ndarray, pred_labels: np.ndarray, gt_raster: np.ndarray,
                    origin: np.ndarray, cell: float, gt_labels: np.ndarray | None = None,
                    min_region_cells: int = 100, domain: np.ndarray | None = None,
                    vote_cell: float | None = 0.1, fill_radius: float = 0.5,
                    with_ceilings: bool = False) -> FloorMetrics:
    """All metrics of a per-point prediction against a ground-truth floor raster.

    Parameters
    ----------
    points : (N, 3) float [m]
    pred_labels : (N,) int
        Predicted room per point, -1 = none.
    gt_raster : (nx, ny) int
        Ground-truth room per floor cell (cell (i, j) = x index i, y index j), -1 = none.
    origin : (2,) float [m]
        Corner of cell (0, 0) of ``gt_raster``.
    cell : float [m]
        Cell size of ``gt_raster``.
    gt_labels : (N,) int, optional
        Ground-truth room per point; when given, the ARI is computed too.
    min_region_cells, domain
        See :func:`floor_metrics`.
    vote_cell, fill_radius
        See :func:`rasterize_labels`.
    with_ceilings : bool
        Also fill ``FloorMetrics.ceilings`` (:func:`ceilings`; over the ground-truth rooms,
        whatever ``domain``).
    """
    points = np.asarray(points, dtype=np.float64)
    pred_labels = np.asarray(pred_labels)
    if points.ndim != 2 or points.shape[1] < 2 or len(points) != len(pred_labels):
        raise ValueError(f'points {points.shape} and labels {pred_labels.shape} do not match')
    pred = rasterize_labels(points[:, :2], pred_labels, origin, cell, gt_raster.shape,
                            vote_cell=vote_cell, fill_radius=fill_radius)
    metrics = floor_metrics(gt_raster, pred, min_region_cells=min_region_cells, domain=domain)
    if gt_labels is not None:
        metrics.ari = adjusted_rand_index(gt_labels, pred_labels)
    if with_ceilings:
        metrics.ceilings = ceilings(gt_raster, pred, min_region_cells)
    return metrics
