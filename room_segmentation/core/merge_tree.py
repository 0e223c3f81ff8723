"""§3.3, the ``'persistence'`` variant: rooms as the significant maxima of the PF map (ours).

Where §3.3 leaves freedom (see docs/method.md, "clustering"): the cells with PF >= t form
connected components; lowering t from the maximum, components are born at PF maxima and merge
at saddles (doorways). The merge tree is the level-set tree HDBSCAN builds from a density, with
the PF value as the density. Children that see the same space (D_vis of Eq. (3), or a line of
sight under the ceiling) are one room narrowed by furniture, not two rooms behind a door.
Free space far from every seed that is one space with none of them (a corridor born inside a
room's component) is seeded too before the growth along Eq. (2) paths
(:func:`.cell_graph.grow_clusters`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache, partial

import numpy as np
from scipy import ndimage
from scipy.sparse import csgraph

from .cell_graph import CellFeatures, grow_clusters, relabel
from .cells import symmetric_graph
from .visibility import segments_clear, visibility_distance


def cluster_persistence(feat: CellFeatures, graph, params,
                        raw_pf: np.ndarray | None = None) -> np.ndarray:
    """Rooms as the significant maxima of the PF map (merge tree of its upper level sets).

    The cells with PF >= t form connected components; lowering t from the maximum, components
    are born at PF maxima and merge at saddles (doorways). At a merge, a child component is
    *significant* when its peak exceeds the saddle by ``min_persistence`` and the saddle is
    below ``saddle_ratio`` times its peak, and it covers at least min_room_area / 4 at that
    level. Significant children whose peaks see the same space (D_vis of Eq. (3) between their
    top free voxels below ``vis_merge_threshold``), or whose most open cells (the maxima of
    ``raw_pf``, the uncapped PF) see each other under the ceiling, are alike in width and are
    not joined through a door-wide gap (``sight_test``, ``sight_peak_ratio``,
    ``sight_narrowing_ratio``), are one room narrowed by furniture, not two rooms
    behind a door: a lintel or a wall above a doorway hides one side's ceiling from the other
    (§3.2). Shallow children are promoted by :func:`_distinct_views`. When two or more such groups
    remain, each becomes a room seed (the cells it had just above the saddle); a child that
    joins a seed made at an earlier saddle (the next stretch of a corridor) takes that seed's
    label. A component that never took part in a split is a seed as a whole. Free space far
    from every seed is then seeded by :func:`_seed_remote_space`, and the seeds grow along
    Eq. (2) paths.

    In rooms wider than about twice their height the anisotropic PF saturates at the distance
    to the ceiling, and there furniture lowers the stack maximum by its own height (the free
    space starts above it). ``cluster_cells`` therefore caps the PF at ``pf_cap`` before this
    step, so such dips inside large rooms are not mistaken for doorways.

    Returns
    -------
    (C,) int64 ndarray
        Cluster per cell.
    """
    s = params.voxel_size
    image, raw_image, cell_index = _level_images(feat, raw_pf)
    raw = feat.pf if raw_pf is None else raw_pf
    ii, jj = _image_index(feat)
    step = s / 4.0
    levels = np.arange(feat.pf.max(), feat.pf.min() - step, -step)
    min_cells = max(1, int(round(params.min_room_area / 4.0 / s ** 2)))
    structure = np.ones((3, 3), dtype=bool)
    use_sight = feat.top_z is not None and feat.busy is not None and params.sight_test

    book = _SeedBook(np.full(len(feat.pf), -1, dtype=np.int64))
    prev = None
    for t in levels:
        lab, n = ndimage.label(image >= t, structure=structure)
        idx = np.arange(1, n + 1)
        level = _Level(lab, ndimage.sum_labels(np.ones(image.shape), lab, idx),
                       ndimage.maximum(image, lab, idx), np.zeros(n + 1, dtype=bool))
        if prev is not None:
            # a representative cell of every previous component -> its parent now
            reps = first_maximum_positions(image, prev.lab, prev.peak)
            sight_reps = None
            if use_sight:
                raw_peak = ndimage.maximum(raw_image, prev.lab, np.arange(1, len(prev.peak) + 1))
                sight_reps = cell_index[tuple(np.transpose(first_maximum_positions(
                    raw_image, prev.lab, raw_peak)))]
            parent = np.array([lab[r] for r in reps], dtype=np.int64)
            counts = np.bincount(parent, minlength=n + 1)
            comp = prev.lab[ii, jj]             # previous component of every cell
            for c in np.nonzero(counts >= 2)[0]:
                children = np.nonzero(parent == c)[0]
                sight_points = None
                if sight_reps is not None:  # memoised: each child's points are asked for often
                    sight_points = cache(partial(_child_sight_points, feat, sight_reps, comp,
                                                 prev.seeded, book.seeds, book.reps))
                sig = _significant_children(feat, children, t, prev, min_cells, step,
                                            cell_index, reps, params, sight_points)
                if len(sig) < 2:
                    continue
                units = _candidate_units(sig, prev.seeded, comp, book, cell_index, reps,
                                         sight_points)
                if len(units) < 2:
                    continue
                groups = _see_each_other(feat, units, params, raw if use_sight else None)
                if groups.max() == 0:
                    continue  # they all see the same space: one room narrowed, not a door
                _seed_groups(groups, units, comp, book, prev.peak, cell_index, reps,
                             sight_points)
                level.seeded[c] = True
            np.logical_or.at(level.seeded, parent, prev.seeded[1:])
        prev = level
    if prev is not None:    # components that never split are rooms on their own
        comp = prev.lab[ii, jj]
        for c in np.nonzero(~prev.seeded[1:])[0] + 1:
            book.add(comp == c, (-1, -1, -1))
    if params.remote_distance > 0:
        _seed_remote_space(feat, book, cell_index, raw, params, use_sight)
    grown, _ = grow_clusters(graph, book.seeds)
    return grown


def first_maximum_positions(image: np.ndarray, lab: np.ndarray, peak: np.ndarray
                            ) -> list[tuple]:
    """Position of the maximum of ``image`` in each component 1..n of ``lab``.

    Ties go to the first position in C order: ``ndimage.maximum_position`` breaks them by an
    unstable sort, whose order depends on the CPU's vector instructions, and the PF map and the
    wall clearance are full of ties (distances in whole voxels, the cap). The merge tree
    (§3.3) and the clearance saddles (core/clearance.py) share this rule, so a room's most open
    cell is the same on every machine.

    Parameters
    ----------
    image : (H, W) ndarray
        Values, e.g. the PF map [m].
    lab : (H, W) int ndarray
        Components 1..n; 0 is background.
    peak : (n,) ndarray
        The maximum of ``image`` in each component (``ndimage.maximum``).

    Returns
    -------
    list of (i, j) tuples
        One cell per component that has a cell, in component order.
    """
    top = np.zeros(len(peak) + 1)
    top[1:] = peak
    flat = np.flatnonzero((lab > 0) & (image == top[lab]))
    _, first = np.unique(lab.flat[flat], return_index=True)
    return [tuple(int(v) for v in np.unravel_index(f, image.shape)) for f in flat[first]]


@dataclass
class _Level:
    """Upper level set {PF >= t} of the merge tree: components, their areas and peaks.

    ``seeded[c]`` tells whether component c (1-based, as ``lab``) holds a room seed.
    """

    lab: np.ndarray
    area: np.ndarray
    peak: np.ndarray
    seeded: np.ndarray


@dataclass
class _SeedBook:
    """Room seeds found so far: a seed id per cell, and per seed its (vis cell, sight cell, z)."""

    seeds: np.ndarray
    reps: list = field(default_factory=list)

    def add(self, cells: np.ndarray, rep: tuple[int, int, int]) -> int:
        """Make the still unseeded ``cells`` (bool mask) a new seed; return its id."""
        k = len(self.reps)
        self.seeds[cells & (self.seeds < 0)] = k
        self.reps.append(rep)
        return k


def _image_index(feat: CellFeatures) -> tuple[np.ndarray, np.ndarray]:
    """Position of every cell in the images of :func:`_level_images` : two (C,) int arrays."""
    i0, j0 = feat.cells.min(axis=0)
    return feat.cells[:, 0] - i0, feat.cells[:, 1] - j0


def _level_images(feat: CellFeatures, raw_pf: np.ndarray | None):
    """The PF images the merge tree is built on.

    Returns
    -------
    image, raw_image : 2D float ndarray [m]
        PF and raw (uncapped) PF over the cells' bounding box, -inf outside the cells.
    cell_index : 2D int64 ndarray
        Index of the cell at every pixel, -1 outside.
    """
    image = _cell_image(feat, feat.pf, -np.inf)
    raw_image = _cell_image(feat, feat.pf if raw_pf is None else raw_pf, -np.inf)
    cell_index = _cell_image(feat, np.arange(len(feat.pf)), -1, np.int64)
    return image, raw_image, cell_index


def _cell_image(feat: CellFeatures, values: np.ndarray, fill, dtype=np.float64) -> np.ndarray:
    """Per-cell ``values`` (C,) on the cells' bounding box, ``fill`` elsewhere : 2D ndarray.

    Pixel (i, j) is cell position :func:`_image_index`; the image has ``dtype``.
    """
    ii, jj = _image_index(feat)
    image = np.full((int(ii.max()) + 1, int(jj.max()) + 1), fill, dtype=dtype)
    image[ii, jj] = values
    return image


def _significant_children(feat: CellFeatures, children: np.ndarray, t: float, prev: _Level,
                          min_cells: int, step: float, cell_index: np.ndarray, reps, params,
                          sight_points) -> list[int]:
    """Children (0-based previous components) meeting at level ``t`` that may be rooms.

    A child is significant when its peak exceeds the saddle ``t`` by ``min_persistence``, the
    saddle is below ``saddle_ratio`` times its peak and it covers ``min_cells``; shallower
    children of that size are promoted by :func:`_distinct_views`.
    """
    peak, area = prev.peak, prev.area
    sig = [ch for ch in children
           if peak[ch] - t >= params.min_persistence and t <= params.saddle_ratio * peak[ch]
           and area[ch] >= min_cells]
    weak = [ch for ch in children
            if ch not in sig and area[ch] >= min_cells and peak[ch] - t >= step]
    return sig + _distinct_views(feat, weak, sig, children, cell_index, reps, params,
                                 sight_points)


def _candidate_units(sig: list[int], seeded: np.ndarray, comp: np.ndarray, book: _SeedBook,
                     cell_index: np.ndarray, reps, sight_points) -> list[tuple]:
    """The candidate rooms of a merge: each unseeded child, and every seed inside a seeded one.

    Returns
    -------
    list of tuple
        ``(existing seed id or -1, child, vis rep cell, sight cell, sight z)`` per candidate.
    """
    units = []
    for ch in sig:
        if seeded[ch + 1]:
            units += [(int(k), ch, *book.reps[k]) for k in _seeds_inside(book.seeds, comp, ch)]
        else:
            units.append((-1, ch, int(cell_index[reps[ch]]), *_main_sight_point(sight_points, ch)))
    return units


def _main_sight_point(sight_points, child: int) -> tuple[int, int]:
    """A child's first sight point (cell, z), or (-1, -1) when line-of-sight tests are off."""
    return sight_points(child)[0] if sight_points else (-1, -1)


def _seed_groups(groups: np.ndarray, units: list[tuple], comp: np.ndarray, book: _SeedBook,
                 peak: np.ndarray, cell_index: np.ndarray, reps, sight_points) -> None:
    """Seed one room per group of candidates that holds a new child.

    The new children's cells (just above the saddle) join the seed already in their group (the
    next stretch of a corridor seeded at an earlier saddle), or become a new seed represented
    by the highest of them.
    """
    for g in range(int(groups.max()) + 1):
        members = [units[k] for k in np.nonzero(groups == g)[0]]
        new = [u[1] for u in members if u[0] < 0]
        if not new:
            continue
        old = [u[0] for u in members if u[0] >= 0]
        in_group = np.isin(comp, np.asarray(new) + 1)
        if old:
            book.seeds[in_group & (book.seeds < 0)] = old[0]
            continue
        best = max(new, key=lambda ch: peak[ch])
        book.add(in_group, (int(cell_index[reps[best]]), *_main_sight_point(sight_points, best)))


def _distinct_views(feat: CellFeatures, weak: list[int], strong: list[int],
                    children: np.ndarray, cell_index: np.ndarray, reps, params,
                    sight_points=None) -> list[int]:
    """Children too shallow for the PF test that still see a space of their own.

    A narrow corridor's PF peak is barely above its doors' saddles, yet from its highest free
    voxels one sees along the corridor and not into the rooms (§3.2). A weak child whose D_vis
    to every other child exceeds ``vis_split_threshold`` counts as significant, unless (with
    ``sight_points``) its most open cell is in plain sight of one of the other children's:
    then it is the next stretch of the same corridor or hall, whose D_vis is high only
    because the two see different rooms through their doors, or lie beyond
    ``visibility_range`` of each other's targets.

    Parameters
    ----------
    sight_points : callable, optional
        child -> list of (cell, z) sight points (see :func:`_sight_point`): the child's own,
        or those of the rooms already seeded inside it.

    Returns
    -------
    list of int
        The weak children to promote.
    """
    if feat.visibility is None or params.vis_split_threshold >= 1.0 or not weak:
        return []
    promoted = []
    for ch in weak:
        others = [o for o in children if o != ch]
        a = feat.visibility[feat.superpixel[np.full(len(others), cell_index[reps[ch]])]]
        b = feat.visibility[feat.superpixel[[cell_index[reps[o]] for o in others]]]
        if a[0].sum() == 0:
            continue
        if not np.all(visibility_distance(a, b) > params.vis_split_threshold):
            continue
        if sight_points is not None:
            mine = sight_points(ch)
            theirs = [p for o in others for p in sight_points(o)]
            pairs = [(m, q) for m in mine for q in theirs]
            if pairs and _in_sight(feat, np.asarray([m for m, _ in pairs]),
                                   np.asarray([q for _, q in pairs]), params.voxel_size).any():
                continue
        promoted.append(ch)
    return promoted


def _seed_remote_space(feat: CellFeatures, book: _SeedBook, cell_index: np.ndarray,
                       raw_pf: np.ndarray, params, use_sight: bool) -> None:
    """Seed the free space that lies far from every room seed and sees none of their spaces.

    A corridor that opens into a wider room without narrowing has no PF maximum of its own:
    its PF ridge rises into that room, so the merge tree sees it born with the room and seeds
    only the room's core. Its cells would go to whichever room's door is nearest. The interior
    cells farther than ``remote_distance`` (along the free space) from every seed form
    connected *remote* regions; those of at least ``min_room_area`` are candidate rooms, tested
    against the seeds around them and against one another as at a saddle
    (:func:`_close_pairs`: same view, or in sight and alike in width). A group of remote
    regions close to no seed becomes a new seed; one close to a seed joins it (the next stretch
    of a corridor seeded at a saddle, or the far end of a hall). Without visibility vectors and
    line-of-sight tests there is no such evidence, and remote space is left to the growth.
    """
    if not (_uses_views(feat, params) or use_sight):
        return                              # nothing to tell a corridor from a room's far end
    masks = _remote_regions(feat, book.seeds, cell_index, params)
    if not masks:
        return
    units = [(-1, r, *_region_view(feat, np.nonzero(m)[0], raw_pf, use_sight))
             for r, m in enumerate(masks)]
    for k in _seeds_near(feat, book.seeds, np.logical_or.reduce(masks), cell_index, params):
        if book.reps[k][0] >= 0:        # seeds of never-split components have no view
            units.append((int(k), -1, *book.reps[k]))
    n_units = len(units)
    a, b = np.triu_indices(n_units, k=1)
    remote = np.array([u[0] < 0 for u in units])
    test = remote[a]                        # remote units come first: every pair with one
    a, b = a[test], b[test]
    close = _close_pairs(feat, units, a, b, params, raw_pf if use_sight else None)
    graph = symmetric_graph(n_units, a[close], b[close], np.ones(int(close.sum())))
    _, groups = csgraph.connected_components(graph, directed=False)
    for g in np.unique(groups[remote]):
        members = np.nonzero(groups == g)[0]
        cells = np.logical_or.reduce([masks[units[m][1]] for m in members if remote[m]])
        old = [units[m][0] for m in members if not remote[m]]
        if old:                             # the next stretch of a seeded corridor or hall
            book.seeds[cells & (book.seeds < 0)] = old[0]
            continue
        if cells.sum() * params.voxel_size ** 2 < params.remote_min_area:
            continue                        # a nook the growth fills from its room
        best = max((m for m in members if remote[m]), key=lambda m: feat.pf[units[m][2]])
        book.add(cells, tuple(units[best][2:]))


def _remote_regions(feat: CellFeatures, seeds: np.ndarray, cell_index: np.ndarray,
                    params) -> list[np.ndarray]:
    """Connected regions of cells farther than ``remote_distance`` from every seed.

    The distance runs along the free space (a dilation of the seeds inside the interior cells,
    8-neighbour steps); regions smaller than ``min_room_area`` are dropped.

    Returns
    -------
    list of (C,) bool ndarray
        One cell mask per region.
    """
    s = params.voxel_size
    ii, jj = _image_index(feat)
    free = cell_index >= 0
    seeded = np.zeros(free.shape, dtype=bool)
    seeded[ii, jj] = seeds >= 0
    if not seeded.any():
        return []
    eight = np.ones((3, 3), dtype=bool)
    reach = ndimage.binary_dilation(seeded, structure=eight, iterations=_remote_steps(params),
                                    mask=free)
    regions, n = ndimage.label(free & ~reach, structure=eight)
    min_cells = max(1, int(round(params.min_room_area / s ** 2)))
    area = np.bincount(regions.ravel(), minlength=n + 1)
    region_of = regions[ii, jj]
    return [region_of == r for r in np.nonzero(area[1:] >= min_cells)[0] + 1]


def _seeds_near(feat: CellFeatures, seeds: np.ndarray, cells: np.ndarray, cell_index: np.ndarray,
                params) -> np.ndarray:
    """Ids of the seeds within ``remote_distance`` plus two cells of the ``cells`` mask."""
    ii, jj = _image_index(feat)
    image = np.zeros(cell_index.shape, dtype=bool)
    image[ii, jj] = cells
    near = ndimage.binary_dilation(image, structure=np.ones((3, 3), dtype=bool),
                                   iterations=_remote_steps(params) + 2,
                                   mask=cell_index >= 0)[ii, jj]
    return np.unique(seeds[near & (seeds >= 0)])


def _remote_steps(params) -> int:
    """``remote_distance`` in 8-neighbour cell steps (at least one)."""
    return max(1, int(round(params.remote_distance / params.voxel_size)))


def _region_view(feat: CellFeatures, cells: np.ndarray, raw_pf: np.ndarray,
                 use_sight: bool) -> tuple[int, int, int]:
    """(vis cell, sight cell, sight z) of a candidate made of ``cells`` (indices).

    The vis cell is its capped-PF maximum; the sight cell its raw-PF maximum and the layer the
    median top free voxel under a ceiling (as :func:`_sight_point`); (-1, -1) without sight.
    """
    vis_cell = int(cells[np.argmax(feat.pf[cells])])
    if not use_sight:
        return vis_cell, -1, -1
    return vis_cell, int(cells[np.argmax(raw_pf[cells])]), _median_top(feat, feat.top_z[cells])


def _median_top(feat: CellFeatures, tops: np.ndarray) -> int:
    """Median of the top free voxel layers ``tops``, under a ceiling where there is one.

    The grid's top layer (holes in the scanned ceiling) is left out unless nothing else is left.
    """
    covered = tops[tops < feat.busy.shape[2] - 1]
    return int(np.median(covered if len(covered) else tops))


def _close_pairs(feat: CellFeatures, units: list[tuple], a: np.ndarray, b: np.ndarray, params,
                 raw_pf: np.ndarray | None = None) -> np.ndarray:
    """Whether candidates ``units[a[k]]`` and ``units[b[k]]`` are one space : (len(a),) bool.

    The same view (D_vis below ``vis_merge_threshold``), or, with ``raw_pf``, in plain sight
    and alike in width; see :func:`_see_each_other`.
    """
    close = np.zeros(len(a), dtype=bool)
    if _uses_views(feat, params):
        vis = feat.visibility[feat.superpixel[np.asarray([u[2] for u in units])]]
        tot = vis[a].sum(axis=1) + vis[b].sum(axis=1)
        close |= (visibility_distance(vis[a], vis[b]) < params.vis_merge_threshold) & (tot > 0)
    if raw_pf is not None and feat.busy is not None:
        sight = np.asarray([(u[3], u[4]) for u in units], dtype=np.int64)
        peak = raw_pf[sight[:, 0]]
        alike = np.minimum(peak[a], peak[b]) >= params.sight_peak_ratio * np.maximum(peak[a],
                                                                                    peak[b])
        test = alike & ~close
        if test.any():
            seen = _in_sight(feat, sight[a[test]], sight[b[test]], params.voxel_size)
            close[test] = seen
            if params.sight_narrowing_ratio > 0 and seen.any():
                k = np.flatnonzero(test)[seen]              # pairs in sight: their gaps
                narrowest = _narrowest_between(feat, raw_pf, sight[a[k], 0], sight[b[k], 0])
                low = np.minimum(peak[a[k]], peak[b[k]])
                close[k] = narrowest >= params.sight_narrowing_ratio * low
    return close


def _narrowest_between(feat: CellFeatures, raw_pf: np.ndarray, a: np.ndarray,
                       b: np.ndarray) -> np.ndarray:
    """Lowest raw PF [m] on the straight line from cell ``a[k]`` to cell ``b[k]`` : (M,) float.

    The PF of a cell is about its distance to the nearest obstacle (§3.2), so this is half the
    width of the narrowest gap the line passes. Only interior cells count (a line crosses
    columns without interior under furniture and where the scan has holes); a line over no
    interior cell gets +inf.
    """
    image = _cell_image(feat, raw_pf, np.inf)
    corner = feat.cells.min(axis=0)
    src = feat.cells[a].astype(np.float64)
    d = feat.cells[b] - src
    n = np.ceil(2.0 * np.abs(d).max(axis=1)).astype(np.int64) + 1
    out = np.empty(len(a))
    for k in range(len(a)):
        f = np.linspace(0.0, 1.0, n[k] + 1)[:, None]
        ij = np.rint(src[k] + f * d[k]).astype(np.int64) - corner
        out[k] = image[ij[:, 0], ij[:, 1]].min()
    return out


def _uses_views(feat: CellFeatures, params) -> bool:
    """Whether candidates are compared by D_vis (visibility vectors and the merge test on)."""
    return feat.visibility is not None and params.vis_merge_threshold > 0


def _see_each_other(feat: CellFeatures, units: list[tuple], params,
                    raw_pf: np.ndarray | None = None) -> np.ndarray:
    """Group candidate rooms that see the same space, or see each other.

    Two candidates are one room when the visibility vectors of their representatives nearly
    agree (D_vis of Eq. (3) below ``vis_merge_threshold``; two cells that see nothing at all
    are no evidence). With ``raw_pf`` (the line-of-sight test on), they are one room too when
    their most open cells see each other (:func:`_in_sight`) and their raw PF peaks are alike
    (the lower at least ``sight_peak_ratio`` of the higher) and the line between them does not
    narrow below ``sight_narrowing_ratio`` of the lower peak (:func:`_narrowest_between`): the
    stretches of one corridor, split by the bumps its doors and cupboards make in the PF, have
    about the same width and lie in plain sight of one another; a room seen from a corridor
    through a wide opening is wider than the corridor, and stays a room; two wide rooms in
    sight through a gap a door wide are two rooms.

    Parameters
    ----------
    feat : CellFeatures
    units : list of tuple
        Per candidate ``(seed or -1, child, vis cell, sight cell, sight z)``; the vis cell is its
        capped-PF peak, the sight cell and z come from :func:`_sight_point`.
    params : SegmentationParams
    raw_pf : (C,) float ndarray, optional
        Uncapped PF per cell; None skips the line-of-sight test.

    Returns
    -------
    (len(units),) int64 ndarray
        Group id per candidate, 0..G-1.
    """
    n = len(units)
    a, b = np.triu_indices(n, k=1)
    close = _close_pairs(feat, units, a, b, params, raw_pf)
    graph = symmetric_graph(n, a[close], b[close], np.ones(int(close.sum())))
    _, groups = csgraph.connected_components(graph, directed=False)
    return relabel(groups)


def _sight_point(feat: CellFeatures, sight_reps: np.ndarray, child: int,
                 cell_comp: np.ndarray) -> tuple[int, int]:
    """Cell and voxel layer from which a candidate room looks at the others.

    The cell is the candidate's raw-PF maximum (its most open spot); the layer is the median
    top free voxel of the candidate's cells, leaving out the stacks whose top free voxel is
    the top of the grid (holes in the scanned ceiling), so the sight line runs under the
    ceiling and a lintel over a doorway blocks it.

    Returns
    -------
    (cell, z) : tuple of int
    """
    return int(sight_reps[child]), _median_top(feat, feat.top_z[cell_comp == child + 1])


def _child_sight_points(feat: CellFeatures, sight_reps, comp: np.ndarray, seeded: np.ndarray,
                        seeds: np.ndarray, seed_reps: list, child: int) -> list[tuple[int, int]]:
    """Sight points of a child: its own, or those of the rooms already seeded inside it."""
    if seeded[child + 1]:
        return [tuple(seed_reps[k][1:]) for k in _seeds_inside(seeds, comp, child)]
    return [_sight_point(feat, sight_reps, child, comp)]


def _seeds_inside(seeds: np.ndarray, comp: np.ndarray, child: int) -> np.ndarray:
    """Ids of the room seeds among the cells of component ``child`` (comp == child + 1)."""
    return np.unique(seeds[(comp == child + 1) & (seeds >= 0)])


def _in_sight(feat: CellFeatures, a: np.ndarray, b: np.ndarray, voxel_size: float,
              max_range: float = np.inf) -> np.ndarray:
    """Whether sight points a[k] and b[k] see each other under the ceiling (§3.2).

    A scanned wall has holes (voxels no point fell in), and one sight line through such a hole
    would join two rooms. The test therefore needs a beam three lines wide and two layers high
    to be clear: the line between the two cells and its neighbours one voxel to either side, or
    the line and the two next to it on one side (so a cell next to a cupboard can look past
    it); each line at the lower of the two layers and one layer below it, or one and two
    layers below it. A flat ceiling near a layer boundary falls in one layer in some columns
    and in the next in others, so the two points' layer (the median top free voxel of their
    own cells) can lie in the ceiling between them; the lower beam passes under it. An
    opening wide enough to walk through passes a beam; a lintel two layers deep or more (a
    door 2.1 m high under a 2.5 m ceiling: 0.4 m) stops every one. Sight has no range limit by
    default: the far end of a straight 40 m corridor is in plain sight.

    Parameters
    ----------
    feat : CellFeatures
    a, b : (M, 2) int ndarray
        (cell, z) per candidate (see :func:`_sight_point`).
    voxel_size : float [m]
    max_range : float [m]
        Pairs farther apart are not in sight.

    Returns
    -------
    (M,) bool ndarray
    """
    a = np.asarray(a, dtype=np.int64).reshape(-1, 2)
    b = np.asarray(b, dtype=np.int64).reshape(-1, 2)
    if len(a) == 0:
        return np.zeros(0, dtype=bool)
    shape = np.asarray(feat.busy.shape)
    src = feat.cells[a[:, 0]].astype(np.float64)
    dst = feat.cells[b[:, 0]].astype(np.float64)
    z = np.minimum(a[:, 1], b[:, 1])
    d = dst - src
    length = np.linalg.norm(d, axis=1)
    side = np.column_stack([-d[:, 1], d[:, 0]]) / np.maximum(length, 1e-9)[:, None]
    starts, ends = [], []
    shifts = (-2.0, -1.0, 0.0, 1.0, 2.0)
    layers = (0, -1, -2)
    for shift in shifts:
        for dz in layers:
            starts.append(np.column_stack([np.rint(src + shift * side), z + dz]))
            ends.append(np.column_stack([np.rint(dst + shift * side), z + dz]))
    starts = np.clip(np.concatenate(starts).astype(np.int64), 0, shape - 1)
    ends = np.clip(np.concatenate(ends).astype(np.int64), 0, shape - 1)
    line_clear = segments_clear(feat.busy, starts, ends).reshape(len(shifts), len(layers),
                                                                 len(a))
    # per lateral shift, two adjacent layers: z and z - 1, or z - 1 and z - 2 under a
    # ceiling that lies a layer lower between the two points
    line_clear = line_clear[:, 1] & (line_clear[:, 0] | line_clear[:, 2])
    # a beam three lines wide that holds the centre line: shifts (-2..0), (-1..1) or (0..2)
    clear = np.zeros(len(a), dtype=bool)
    for lo in range(3):
        clear |= line_clear[lo:lo + 3].all(axis=0)
    return clear & (length * voxel_size <= max_range)
