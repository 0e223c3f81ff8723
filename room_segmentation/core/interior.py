"""§3.1 Interior vs exterior free space: enclosure evidence, Eq. (1), and the MRF min-cut."""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from room_segmentation.core.free_space import longest_runs, lowest_layer


def busy_below_above(busy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Whether some busy voxel lies strictly below / above each voxel in its stack.

    Parameters
    ----------
    busy : (nx, ny, nz) bool ndarray

    Returns
    -------
    below, above : (nx, ny, nz) bool ndarray
        The indicators 1(z-) and 1(z+) of Eq. (1).
    """
    below = np.zeros_like(busy)
    below[:, :, 1:] = np.logical_or.accumulate(busy, axis=2)[:, :, :-1]
    above = np.zeros_like(busy)
    above[:, :, :-1] = np.logical_or.accumulate(busy[:, :, ::-1], axis=2)[:, :, ::-1][:, :, 1:]
    return below, above


def _shift_y(a: np.ndarray, delta: int) -> np.ndarray:
    """``out[y] = a[y + delta]`` along axis 0 of a (ny, nz) slice, False past the border."""
    if delta == 0:
        return a
    out = np.zeros_like(a)
    if delta > 0:
        out[:-delta] = a[delta:]
    else:
        out[-delta:] = a[:delta]
    return out


def _march_primary_x(busy: np.ndarray, slope: float, step: int) -> np.ndarray:
    """Ray hits along a direction whose x component dominates (|dy/dx| <= 1).

    The digital ray through voxel (x, y) moves to x + step and to y + round(slope*(x+step)) -
    round(slope*x); when y changes, the voxel beside it is checked too, so the ray is
    4-connected and cannot slip between the voxels of a diagonal one-voxel wall.
    """
    nx = busy.shape[0]
    hit = np.zeros_like(busy)
    offsets = np.round(slope * np.arange(nx)).astype(np.int64)
    xs = range(nx - 1, -1, -1) if step > 0 else range(nx)
    prev = None
    for x in xs:
        if prev is None:
            hit[x] = False
        else:
            delta = int(offsets[prev] - offsets[x])
            nxt = _shift_y(hit[prev] | busy[prev], delta)
            if delta != 0:
                nxt = nxt | _shift_y(busy[x], delta)
            hit[x] = nxt
        prev = x
    return hit


def busy_along(busy: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Whether a busy voxel lies along ``direction`` (strictly beyond each voxel).

    Parameters
    ----------
    busy : (nx, ny, nz) bool ndarray
    direction : (3,) float
        Horizontal direction (its z component is ignored); need not be axis-aligned.

    Returns
    -------
    (nx, ny, nz) bool ndarray
        True where marching from the voxel along ``direction`` through the grid meets a busy
        voxel before leaving the grid.
    """
    dx, dy = float(direction[0]), float(direction[1])
    if abs(dx) >= abs(dy):
        return _march_primary_x(busy, dy / dx, 1 if dx > 0 else -1)
    swapped = np.ascontiguousarray(busy.transpose(1, 0, 2))
    hit = _march_primary_x(swapped, dx / dy, 1 if dy > 0 else -1)
    return hit.transpose(1, 0, 2)


def _missing_floor(busy: np.ndarray, min_height: int, reach: int,
                   wall: np.ndarray | None = None):
    """Floor level and lifted stacks for :func:`lay_missing_floor`.

    Returns ``(level, lifted, share)``: the layer of the nearest wall's foot per stack, the
    lifted stacks and their share of the non-empty stacks; ``None`` when no wall stands.
    ``wall`` : (nx, ny) bool, the wall stacks (default: a busy run of ``min_height``).
    """
    nz = busy.shape[2]
    nonempty = busy.any(axis=2)
    low = lowest_layer(busy).astype(np.int32)
    lowest_near = ndimage.minimum_filter(low, size=2 * reach + 1, mode='constant', cval=nz)
    if wall is None:
        wall = longest_runs(busy)[0] >= min_height
    foot = wall & (low - lowest_near < min_height)
    if not foot.any():
        return None
    nearest = ndimage.distance_transform_edt(~foot, return_distances=False,
                                             return_indices=True)
    level = low[nearest[0], nearest[1]]
    lifted = nonempty & (low - level >= min_height)
    return level, lifted, lifted.sum() / nonempty.sum()


def lay_missing_floor(busy: np.ndarray, min_height: int, min_share: float = 0.0,
                      reach: int = 16) -> tuple[np.ndarray, int]:
    """Lay a floor under a cloud whose floor was left out (not in the paper).

    Eq. (1) weighs the floor most (w1 = 0.43 of 1): a free voxel with nothing busy below it
    is exterior, however well walls and a ceiling enclose it. Mapping stacks often remove the
    ground before they publish a map (ground segmentation for navigation, a crop just above
    the floor), and such a cloud loses almost every room. It keeps the walls' feet, though: a
    wall stands on the floor. A *wall* here is a stack whose longest busy run is at least
    ``min_height`` voxels; its *foot* (its lowest busy voxel) counts when it lies within
    ``min_height`` of the lowest one within ``reach`` cells, so a lintel or a beam hanging from
    the ceiling is not taken for a wall standing on the floor. Every stack takes the floor
    level of the nearest foot, which follows a tilted or stepped floor, and is *lifted* when
    its own lowest busy voxel lies at least ``min_height`` above that level: a ceiling with
    nothing under it, or the top of a cupboard whose floor the scan did not see. A scan with
    its floor has few lifted stacks; the same scan with the floor left out has most of its
    non-empty stacks lifted (docs/method.md, "Missing floor", gives the shares measured). So
    the floor is laid, one busy voxel at the level of the nearest foot under each lifted stack,
    only when at least ``min_share`` of the non-empty stacks are lifted, and a scan that has
    its floor is left exactly as it is. Low furniture (a desk top under ``min_height``) and
    empty stacks get no floor under them.

    Parameters
    ----------
    busy : (nx, ny, nz) bool ndarray
        Busy voxels after the vertical morphology.
    min_height : int
        Least height [voxels] of a wall's run and of the gap under a lifted stack; 0 leaves
        ``busy`` as it is.
    min_share : float in [0, 1]
        Least share of the non-empty stacks that must be lifted for a floor to be laid.
    reach : int
        Half-width [cells] of the square in which a wall's foot must be among the lowest.

    Returns
    -------
    busy : (nx, ny, nz) bool ndarray
        ``busy`` itself when nothing is laid.
    laid : int
        Stacks given a floor voxel.
    """
    if min_height <= 0 or busy.shape[2] < 2:
        return busy, 0
    found = _missing_floor(busy, min_height, reach)
    if found is None:
        return busy, 0
    level, lifted, share = found
    if not lifted.any() or share < min_share:
        return busy, 0
    out = busy.copy()
    i, j = np.nonzero(lifted)
    out[i, j, level[i, j]] = True
    return out, int(lifted.sum())


WALL_MAX_GAP = 1.5
"""Free gaps [m] up to this long inside a stack do not break a wall (:func:`wall_stacks`): a
sparse band samples a wall with gaps, while a room's free height (2.1 m under a lintel, more
under a ceiling) is longer."""
ENCLOSURE_RAYS = 16
"""Horizontal rays cast from each stack by :func:`enclosed_stacks`, evenly around from dom1."""
ENCLOSURE_HIT_SHARE = 0.75
"""A stack is enclosed when at least this share of its rays meets a wall: a door or a window
lets one or two of them out, the space outside a building or in a notch of it at least four
(docs/method.md, "Walls alone")."""


def close_short_gaps(busy: np.ndarray, max_gap: int) -> np.ndarray:
    """Busy voxels with every free run of at most ``max_gap`` voxels between two busy ones filled.

    Parameters
    ----------
    busy : (nx, ny, nz) bool ndarray
    max_gap : int
        Longest free run [voxels] filled; free runs open below or above are never filled.

    Returns
    -------
    (nx, ny, nz) bool ndarray
    """
    nz = busy.shape[2]
    below = np.empty(busy.shape, dtype=np.int32)   # free voxels since the last busy one
    above = np.empty(busy.shape, dtype=np.int32)
    for out, layers in ((below, range(nz)), (above, range(nz - 1, -1, -1))):
        run = np.full(busy.shape[:2], nz + 1, dtype=np.int32)
        for z in layers:
            run = np.where(busy[:, :, z], 0, run + 1)
            out[:, :, z] = run
    return busy | ((below <= nz) & (above <= nz) & (below + above - 1 <= max_gap))


def wall_stacks(busy: np.ndarray, min_height: int, max_gap: int) -> np.ndarray:
    """Stacks with a busy run of ``min_height`` voxels once free gaps of ``max_gap`` are closed.

    Parameters
    ----------
    busy : (nx, ny, nz) bool ndarray
    min_height, max_gap : int [voxels]

    Returns
    -------
    (nx, ny) bool ndarray
    """
    return longest_runs(close_short_gaps(busy, max_gap))[0] >= min_height


def enclosed_stacks(wall: np.ndarray, dom1: np.ndarray, rays: int = ENCLOSURE_RAYS,
                    hit_share: float = ENCLOSURE_HIT_SHARE) -> np.ndarray:
    """Stacks off the walls from which most horizontal rays meet a wall (not in the paper).

    The 2D counterpart of the horizontal indicators of Eq. (1): where 1(dom1) and 1(dom2) ask
    for a busy voxel both ways along two directions, this casts ``rays`` rays evenly around,
    the first along ``dom1``, through the wall mask and counts those that meet a wall.

    Parameters
    ----------
    wall : (nx, ny) bool ndarray
        Wall stacks.
    dom1 : (3,) float
        First dominant direction (horizontal).
    rays : int
    hit_share : float in [0, 1]

    Returns
    -------
    (nx, ny) bool ndarray
        Stacks that are not wall and whose rays meet a wall at least ``hit_share * rays`` times.
    """
    column = wall[:, :, None]
    base = np.arctan2(dom1[1], dom1[0])
    hits = np.zeros(wall.shape, dtype=np.int32)
    for angle in base + 2 * np.pi * np.arange(rays) / rays:
        hits += busy_along(column, np.array([np.cos(angle), np.sin(angle), 0.0]))[:, :, 0]
    return (hits >= hit_share * rays) & ~wall


def _floor_inside_walls(busy: np.ndarray, min_height: int, reach: int, dom1: np.ndarray,
                        max_gap: int):
    """Floor level, enclosed stacks and their empty share for :func:`lay_floor_inside_walls`.

    Returns ``(level, enclosed, share)``; ``None`` when no wall stands or none encloses a stack.
    """
    nonempty = busy.any(axis=2)
    wall = wall_stacks(busy, min_height, max_gap)
    # the feet of walls with a busy run that tall (as for the missing floor), else of these
    found = _missing_floor(busy, min_height, reach)
    if found is None:
        found = _missing_floor(busy, min_height, reach, wall)
    if found is None:
        return None
    enclosed = enclosed_stacks(wall, dom1)
    if not enclosed.any():
        return None
    empty = enclosed & ~nonempty
    return found[0], enclosed, empty.sum() / enclosed.sum()


def lay_floor_inside_walls(busy: np.ndarray, min_height: int, dom1: np.ndarray,
                           min_share: float, reach: int = 16, *,
                           max_gap: int) -> tuple[np.ndarray, int]:
    """Lay a floor inside the walls of a cloud that holds walls alone (not in the paper).

    A band of heights cut out of a map for a 2D costmap, or a cloud cropped above the floor and
    below the ceiling, keeps the walls and the furniture but neither floor nor ceiling: the
    stacks of the rooms are empty, nothing is busy below their free space, and Eq. (1) finds
    no interior (w1 = 0.43). :func:`lay_missing_floor` cannot help, as it lays a floor only
    under stacks that hold something. Here the stacks the walls enclose
    (:func:`enclosed_stacks`; a wall is a stack with a busy run of ``min_height`` once its
    free gaps of at most ``max_gap`` are closed, :func:`wall_stacks`, since a sparse band
    samples a wall with gaps) get a floor at the level of the nearest wall's foot
    (:func:`_missing_floor`: of the walls with a busy run that tall, or, where none has one,
    of these) when at least ``min_share`` of them are empty: a scan with its floor or its
    ceiling has few empty stacks inside its walls, a band of walls has most of them empty
    (docs/method.md, "Walls alone", gives the shares measured). The ceiling is left
    to the virtual one over the grid (:func:`.potential_field.anisotropic_potential_field`);
    floor, walls and the horizontal indicators of Eq. (1) then make the rooms interior.

    Parameters
    ----------
    busy : (nx, ny, nz) bool ndarray
        Busy voxels after the vertical morphology.
    min_height : int
        Least height [voxels] of a wall's busy run; 0 leaves ``busy`` as it is.
    dom1 : (3,) float
        First dominant direction.
    min_share : float in [0, 1]
        Least share of the enclosed stacks that must be empty for the floor to be laid.
    reach : int
        As for :func:`lay_missing_floor`.
    max_gap : int
        Longest free gap [voxels] that does not break a wall (``WALL_MAX_GAP``).

    Returns
    -------
    busy : (nx, ny, nz) bool ndarray
        ``busy`` itself when nothing is laid.
    laid : int
        Stacks given a floor voxel (every enclosed stack).
    """
    if min_height <= 0 or busy.shape[2] < 2:
        return busy, 0
    found = _floor_inside_walls(busy, min_height, reach, dom1, max_gap)
    if found is None or found[2] < min_share:
        return busy, 0
    level, enclosed, _ = found
    out = busy.copy()
    i, j = np.nonzero(enclosed)
    out[i, j, level[i, j]] = True
    return out, int(len(i))


def close_holes(indicator: np.ndarray, iterations: int) -> np.ndarray:
    """Fill holes in each horizontal layer of an indicator by a binary closing.

    Scans leave holes in floors and ceilings (shadows behind furniture, sparse far ranges);
    the paper notes the method suffers there (§4.2, "very sparse point cloud data with
    multiple holes ... can be mitigated by extending the criteria of the interior space").
    A closing fills holes narrower than about twice ``iterations`` voxels without growing the
    indicator past its outer boundary.

    Parameters
    ----------
    indicator : (nx, ny, nz) bool ndarray
    iterations : int
        Radius of the closing in voxels; 0 returns the input.

    Returns
    -------
    (nx, ny, nz) bool ndarray
    """
    if iterations <= 0:
        return indicator
    structure = np.zeros((3, 3, 3), dtype=bool)
    structure[:, :, 1] = True
    closed = ndimage.binary_closing(indicator, structure=structure, iterations=iterations,
                                    border_value=0)
    return indicator | closed


def fill_enclosed_holes(indicator: np.ndarray, max_cells: int) -> np.ndarray:
    """Fill, layer by layer, the holes of an indicator that it encloses completely.

    A stripe of floor the scanner missed far from every tripod is surrounded by floor and by
    the walls (whose voxels have busy space below them too); the free space outside the
    building is not enclosed. Holes of at most ``max_cells`` cells are filled, so that an
    enclosed courtyard stays open.

    Parameters
    ----------
    indicator : (nx, ny, nz) bool ndarray
    max_cells : int
        Largest hole filled [cells]; 0 returns the input.

    Returns
    -------
    (nx, ny, nz) bool ndarray
    """
    if max_cells <= 0:
        return indicator
    out = indicator.copy()
    for z in range(indicator.shape[2]):
        layer = indicator[:, :, z]
        if not layer.any():
            continue
        holes = ndimage.binary_fill_holes(layer) & ~layer
        if not holes.any():
            continue
        lab, n = ndimage.label(holes)
        size = np.bincount(lab.ravel(), minlength=n + 1)
        small = size <= max_cells
        small[0] = False
        out[:, :, z] |= small[lab]
    return out


def enclosure_evidence(busy: np.ndarray, directions: np.ndarray, weights,
                       hole_closing: int = 0, hole_fill: int = 0) -> np.ndarray:
    """Evidence E(v) of Eq. (1) that a free voxel is enclosed, i.e. interior.

    ``E = w1 1(z-) + w2 1(z+) + w3 1(z) + w4 1(dom1) + w5 1(dom2)``, where 1(z) means busy both
    below and above, and 1(dom_i) busy voxels both ways along dom_i.

    Parameters
    ----------
    busy : (nx, ny, nz) bool ndarray
        Busy voxels after the vertical morphology.
    directions : (2, 3) float ndarray
        dom1 and dom2.
    weights : sequence of 5 float
        w1..w5 (paper: 0.43, 0.1425, 0.1425, 0.1425, 0.1425).
    hole_closing : int
        Radius [voxels] of the per-layer closing applied to 1(z-) and 1(z+), see
        :func:`close_holes`; 0 = the paper's indicators exactly.
    hole_fill : int
        Largest enclosed hole [cells] filled in 1(z-) and 1(z+), see
        :func:`fill_enclosed_holes`; 0 = off.

    Returns
    -------
    (nx, ny, nz) float32 ndarray
        E(v) for free voxels divided by the sum of the weights (1 with the paper's values), so
        it lies in [0, 1]; 0 for busy voxels.
    """
    w1, w2, w3, w4, w5 = weights
    below, above = busy_below_above(busy)
    below = fill_enclosed_holes(close_holes(below, hole_closing), hole_fill)
    above = fill_enclosed_holes(close_holes(above, hole_closing), hole_fill)
    evidence = (w1 * below + w2 * above + w3 * (below & above)).astype(np.float32)
    for w, d in ((w4, directions[0]), (w5, directions[1])):
        both = busy_along(busy, d) & busy_along(busy, -np.asarray(d))
        evidence += np.float32(w) * both
    total = float(sum(weights))
    if total > 0:
        evidence /= np.float32(total)
    evidence[busy] = 0.0
    return evidence


def interior_min_cut(evidence: np.ndarray, free: np.ndarray, smoothness: float) -> np.ndarray:
    """Label free voxels interior/exterior with a Potts MRF solved by min-cut (§3.1).

    Data term: labelling a free voxel exterior costs E(v), interior costs 1 - E(v) (E is
    normalised to [0, 1] by the sum of the weights). Smoothness: ``smoothness`` for every
    6-neighbour pair of free voxels with different labels. Solved exactly with the
    Boykov-Kolmogorov max-flow of PyMaxflow (ref. [15]).

    Parameters
    ----------
    evidence : (nx, ny, nz) float ndarray
        E(v) in [0, 1].
    free : (nx, ny, nz) bool ndarray
        Free voxels (graph nodes); busy voxels take no part.
    smoothness : float
        Potts weight E(l) (paper: 0.6).

    Returns
    -------
    (nx, ny, nz) bool ndarray
        Interior free voxels.
    """
    import maxflow

    graph = maxflow.Graph[float]()
    nodes = graph.add_grid_nodes(free.shape)
    for axis in range(3):
        pair = np.zeros_like(free)
        sl_a = [slice(None)] * 3
        sl_b = [slice(None)] * 3
        sl_a[axis] = slice(0, -1)
        sl_b[axis] = slice(1, None)
        pair[tuple(sl_a)] = free[tuple(sl_a)] & free[tuple(sl_b)]
        structure = np.zeros((3, 3, 3))
        idx = [1, 1, 1]
        idx[axis] = 2
        structure[tuple(idx)] = 1.0
        graph.add_grid_edges(nodes, weights=pair * smoothness, structure=structure,
                             symmetric=True)
    e = np.where(free, np.clip(evidence, 0.0, 1.0), 0.0)
    # source side = interior: cutting the source edge (cost e) makes a voxel exterior
    graph.add_grid_tedges(nodes, e, np.where(free, 1.0 - e, 0.0))
    graph.maxflow()
    exterior = graph.get_grid_segments(nodes)
    return free & ~exterior
