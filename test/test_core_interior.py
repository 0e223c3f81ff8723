"""§3.1 interior free space: busy_along, Eq. (1), missing floors, the Potts MRF min-cut."""

from core_fixtures import box_shell
import numpy as np
import pytest

from room_segmentation.core import SegmentationParams
from room_segmentation.core.directions import UP_MIN_SHARE
from room_segmentation.core.free_space import longest_runs
from room_segmentation.core.interior import (
    _floor_inside_walls,
    _missing_floor,
    busy_along,
    busy_below_above,
    close_holes,
    close_short_gaps,
    enclosed_stacks,
    enclosure_evidence,
    fill_enclosed_holes,
    interior_min_cut,
    lay_floor_inside_walls,
    lay_missing_floor,
    wall_stacks,
)
from room_segmentation.core.pipeline import lay_floors

PAPER_WEIGHTS = (0.43, 0.1425, 0.1425, 0.1425, 0.1425)
X, Y = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])


# --- busy_along ------------------------------------------------------------------------------

def brute_force_busy_along(busy, direction):
    """The digital ray documented in interior.py, marched voxel by voxel.

    For |dx| >= |dy|, with slope = dy / dx and off(x) = round(slope * x), the ray from (x0, y0)
    visits x_k = x0 + k * sign(dx) at y_k = y0 + off(x_k) - off(x0), k = 1, 2, ...; when y
    changes between two steps, the voxel (x_{k-1}, y_k) beside the step is visited as well
    (4-connected ray). It stops at the grid border. |dy| > |dx| swaps the roles of x and y.
    """
    dx, dy = float(direction[0]), float(direction[1])
    swap = abs(dy) > abs(dx)
    grid = busy.transpose(1, 0, 2) if swap else busy
    if swap:
        dx, dy = dy, dx
    nx, ny, nz = grid.shape
    slope, step = dy / dx, (1 if dx > 0 else -1)

    def off(x):
        return int(np.round(slope * x))

    out = np.zeros_like(grid)
    for x0 in range(nx):
        for y0 in range(ny):
            visited = []
            px, py = x0, y0
            x = x0 + step
            while 0 <= x < nx:
                y = y0 + off(x) - off(x0)
                if y != py:
                    if not 0 <= y < ny:
                        break
                    visited.append((px, y))
                if not 0 <= y < ny:
                    break
                visited.append((x, y))
                px, py, x = x, y, x + step
            for vx, vy in visited:
                out[x0, y0] |= grid[vx, vy]
    return out.transpose(1, 0, 2) if swap else out


DIRECTIONS_DEG = [0, 90, 180, 270, 23, 45, 135, -45, 61, 200, 247, 313, 100]


@pytest.mark.parametrize('deg', DIRECTIONS_DEG)
def test_busy_along_matches_brute_force_ray_march(deg):
    rng = np.random.default_rng(deg % 360)
    d = np.array([np.cos(np.radians(deg)), np.sin(np.radians(deg)), 0.7])   # z is ignored
    for shape, density in (((9, 7, 3), 0.08), ((6, 11, 2), 0.15)):
        busy = rng.random(shape) < density
        np.testing.assert_array_equal(busy_along(busy, d), brute_force_busy_along(busy, d))


@pytest.mark.parametrize('axis, sign', [(0, 1), (0, -1), (1, 1), (1, -1)])
def test_busy_along_axis_equals_cumulative_or(axis, sign):
    rng = np.random.default_rng(7)
    busy = rng.random((8, 9, 4)) < 0.1
    d = np.zeros(3)
    d[axis] = sign
    expected = np.zeros_like(busy)
    for idx in np.ndindex(busy.shape):
        line = list(idx)
        k = idx[axis] + sign
        while 0 <= k < busy.shape[axis]:
            line[axis] = k
            expected[idx] |= busy[tuple(line)]
            k += sign
    np.testing.assert_array_equal(busy_along(busy, d), expected)


@pytest.mark.parametrize('deg', [91, 100, 120, 135, 150, 170, 179])
def test_one_voxel_thick_diagonal_wall_is_never_crossed(deg):
    n = 12
    busy = np.zeros((n, n, 2), dtype=bool)
    idx = np.arange(n)
    busy[idx, idx, :] = True                     # 8-connected wall x == y
    ii, jj = np.meshgrid(idx, idx, indexing='ij')
    below = ii > jj
    toward = np.array([np.cos(np.radians(deg)), np.sin(np.radians(deg)), 0.0])  # dx<0<dy
    hit = busy_along(busy, toward)
    assert hit[below].all()                       # a 4-connected ray must meet the wall
    assert not hit[ii < jj].any()                 # moving away from the wall, nothing else
    away = busy_along(busy, -toward)
    assert not away[below].any()
    assert away[ii < jj].all()


# --- Eq. (1) ---------------------------------------------------------------------------------

def test_busy_below_above_brute_force():
    rng = np.random.default_rng(2)
    busy = rng.random((4, 3, 9)) < 0.2
    below, above = busy_below_above(busy)
    for i, j, k in np.ndindex(busy.shape):
        assert below[i, j, k] == busy[i, j, :k].any()
        assert above[i, j, k] == busy[i, j, k + 1:].any()


def test_evidence_is_one_inside_a_closed_box_and_zero_on_busy():
    busy, inside = box_shell((10, 9, 7), (1, 1, 1), (8, 7, 5))
    e = enclosure_evidence(busy, np.array([X, Y]), PAPER_WEIGHTS)
    assert e.dtype == np.float32
    np.testing.assert_allclose(e[inside], 1.0, rtol=0, atol=1e-6)
    assert (e[busy] == 0).all()


def test_evidence_equals_weighted_sum_of_indicators():
    rng = np.random.default_rng(11)
    busy = rng.random((7, 6, 8)) < 0.15
    weights = (0.5, 0.2, 0.1, 0.15, 0.05)
    e = enclosure_evidence(busy, np.array([X, Y]), weights)
    for i, j, k in np.ndindex(busy.shape):
        if busy[i, j, k]:
            assert e[i, j, k] == 0.0
            continue
        below, above = busy[i, j, :k].any(), busy[i, j, k + 1:].any()
        dom1 = busy[:i, j, k].any() and busy[i + 1:, j, k].any()
        dom2 = busy[i, :j, k].any() and busy[i, j + 1:, k].any()
        want = (0.5 * below + 0.2 * above + 0.1 * (below and above) + 0.15 * dom1
                + 0.05 * dom2) / 1.0
        assert abs(e[i, j, k] - want) < 1e-6, (i, j, k)


def test_evidence_is_normalised_by_the_weight_sum():
    busy, inside = box_shell((6, 6, 6), (0, 0, 0), (5, 5, 5), ceiling=False)
    e = enclosure_evidence(busy, np.array([X, Y]), (2.0, 1.0, 1.0, 3.0, 3.0))
    np.testing.assert_allclose(e[inside], (2.0 + 3.0 + 3.0) / 10.0, atol=1e-6)


def test_evidence_along_rotated_directions():
    # a room whose walls run along 45 deg: dom1/dom2 diagonal see both ways inside it
    n = 15
    busy = np.zeros((n, n, 5), dtype=bool)
    busy[:, :, 0] = busy[:, :, 4] = True
    ii, jj = np.meshgrid(np.arange(n), np.arange(n), indexing='ij')
    u, v = ii + jj, ii - jj
    wall = (u == 6) | (u == 22) | (v == -7) | (v == 7)
    inner = (u > 6) & (u < 22) & (v > -7) & (v < 7)
    busy[wall] = True
    d1 = np.array([1.0, 1.0, 0.0]) / np.sqrt(2)
    d2 = np.array([1.0, -1.0, 0.0]) / np.sqrt(2)
    e = enclosure_evidence(busy, np.array([d1, d2]), PAPER_WEIGHTS)
    np.testing.assert_allclose(e[inner][:, 1:4], 1.0, atol=1e-6)


def test_hole_closing_fills_a_floor_hole_but_does_not_grow_the_floor():
    busy = np.zeros((9, 9, 5), dtype=bool)
    busy[2:7, 2:7, 0] = True
    busy[4, 4, 0] = False                         # a one-voxel hole
    below, _ = busy_below_above(busy)
    assert not below[4, 4, 1]
    closed = close_holes(below, 1)
    assert closed[4, 4, 1:].all()
    added = closed & ~below
    assert added.sum() == 4 and added[4, 4, 1:].all()  # only the hole's stack, nothing outside
    np.testing.assert_array_equal(close_holes(below, 0), below)


# --- MRF min-cut -----------------------------------------------------------------------------

def test_min_cut_closed_box_is_interior_exactly_inside():
    busy, inside = box_shell((12, 11, 9), (2, 2, 1), (9, 8, 6))
    e = enclosure_evidence(busy, np.array([X, Y]), PAPER_WEIGHTS)
    interior = interior_min_cut(e, ~busy, 0.6)
    np.testing.assert_array_equal(interior, inside)


def test_min_cut_open_box_outside_and_above_are_exterior():
    # no ceiling and the wall x+ missing
    shape, lo, hi = (14, 12, 10), (2, 2, 1), (10, 9, 6)
    busy, inside = box_shell(shape, lo, hi, ceiling=False, walls=('x-', 'y-', 'y+'))
    e = enclosure_evidence(busy, np.array([X, Y]), PAPER_WEIGHTS)
    interior = interior_min_cut(e, ~busy, 0.6)
    outside_footprint = np.ones(shape, dtype=bool)
    outside_footprint[lo[0]:hi[0] + 1, lo[1]:hi[1] + 1, :] = False
    above = np.zeros(shape, dtype=bool)
    above[:, :, hi[2] + 1:] = True
    assert not interior[outside_footprint].any()
    assert not interior[above].any()
    assert not interior[busy].any()


def test_min_cut_follows_the_data_term_without_smoothness():
    rng = np.random.default_rng(4)
    e = rng.random((5, 6, 4)).astype(np.float32)
    free = rng.random((5, 6, 4)) < 0.8
    interior = interior_min_cut(e, free, 0.0)
    np.testing.assert_array_equal(interior, free & (e > 0.5))


def test_fill_enclosed_holes_fills_small_enclosed_holes_only():
    layer = np.zeros((20, 12), dtype=bool)
    layer[1:19, 1:11] = True
    layer[4:7, 4:7] = False          # enclosed 3 x 3 hole: filled
    layer[10:18, 2:10] = False       # enclosed 8 x 8 hole: too big, stays
    layer[0:3, 8:11] = False         # notch open to the outside: stays
    ind = np.repeat(layer[:, :, None], 2, axis=2)
    out = fill_enclosed_holes(ind, max_cells=9)
    assert out[4:7, 4:7].all()
    assert not out[10:18, 2:10].any()
    assert not out[0:3, 8:11].any()
    assert (out | ~ind).all()         # nothing that was set is cleared
    assert fill_enclosed_holes(ind, 0) is ind


# --- the floor of a cloud without one -----------------------------------------------------

def _floorless_rooms(step=0, ceiling=True):
    """Two rooms (x 0-10 and 10-20) whose floor (z = 0) was left out.

    With a ceiling at z = 10 (or none: a cloud cut to a band of heights), a desk top (z = 3) in
    the west room, a door with a lintel (z = 8-9) in the dividing wall. ``step``: the east room
    and its walls stand that many layers higher (a floor that steps up, as a tilted cloud's
    does).
    """
    busy, _ = box_shell((21, 11, 16), (0, 0, 0), (20, 10, 10), floor=False, ceiling=ceiling)
    busy[10, :, :10] = True                     # dividing wall ...
    busy[10, 4:7, :8] = False                   # ... with a door and a lintel over it
    busy[3:6, 3:6, 3] = True                    # desk top
    if step:
        busy[11:] = np.roll(busy[11:], step, axis=2)
    return busy


def test_a_floor_is_laid_at_the_walls_feet_under_a_ceiling_with_nothing_under_it():
    busy = _floorless_rooms()
    out, laid = lay_missing_floor(busy, min_height=6, min_share=0.5, reach=4)
    added = out & ~busy
    assert laid == added.sum() == 18 * 9 - 9 + 3  # not under the desk; under the door's lintel
    assert (np.argwhere(added)[:, 2] == 0).all()  # at the walls' feet
    assert not added[3:6, 3:6].any()
    assert not added[10, :4].any() and not added[10, 7:].any()   # walls stand on the floor
    assert added[10, 4:7, 0].all()              # the lintel is not a wall standing on it
    # the east room's floor two layers higher is followed there (each stack takes the foot
    # of the nearest wall, so the west half of the east room, nearer the dividing wall,
    # takes that wall's)
    stepped = _floorless_rooms(step=2)
    out, laid = lay_missing_floor(stepped, min_height=6, min_share=0.5, reach=4)
    added = np.argwhere(out & ~stepped)
    assert laid == 156
    assert set(added[added[:, 0] < 10, 2].tolist()) == {0}
    assert set(added[added[:, 0] >= 16, 2].tolist()) == {2}


def test_no_floor_is_laid_under_walls_with_neither_floor_nor_ceiling():
    # a cloud cut to a band of heights: the rooms' stacks are empty, like the floor a scan
    # never saw, and only the door's lintel is lifted (3 of 78 non-empty stacks)
    busy = _floorless_rooms(ceiling=False)
    out, laid = lay_missing_floor(busy, min_height=6, min_share=0.5, reach=4)
    assert laid == 0 and out is busy
    out, laid = lay_missing_floor(busy, min_height=6, min_share=0.0, reach=4)
    assert laid == 3 and (out & ~busy)[10, 4:7, 0].all()


def test_a_scan_with_its_floor_is_left_alone():
    busy = _floorless_rooms()
    busy[:, :, 0] = True
    busy[12:19, 2:9, 0] = False                 # a floor hole (shadow) under the ceiling
    out, laid = lay_missing_floor(busy, min_height=6, min_share=0.5, reach=4)
    assert laid == 0 and out is busy
    out, laid = lay_missing_floor(busy, min_height=6, min_share=0.0, reach=4)
    assert laid == 49                           # the gate is what keeps the hole as it is
    for min_height in (0, 12):                  # off, or no run that tall (no wall)
        out, laid = lay_missing_floor(busy, min_height=min_height, reach=4)
        assert laid == 0 and out is busy


def test_missing_floor_brute_force():
    rng = np.random.default_rng(5)
    nx, ny, nz = 14, 11, 12
    busy = np.zeros((nx, ny, nz), dtype=bool)
    busy[2:12, 1:10, 9] = True                  # a ceiling over part of the grid
    for _ in range(10):                         # walls from random feet, ceilings of any height
        i, j = rng.integers(0, nx), rng.integers(0, ny)
        foot = rng.integers(0, 3)
        busy[i, j, foot:rng.integers(foot + 2, nz)] = True
    for _ in range(12):                         # tall runs hanging from above (beams, lintels)
        i, j = rng.integers(0, nx), rng.integers(0, ny)
        busy[i, j, rng.integers(3, 6):] = True
    busy |= rng.random(busy.shape) < 0.02
    min_height, reach = 4, 3
    level, lifted, share = _missing_floor(busy, min_height, reach)
    nonempty = busy.any(axis=2)
    low = np.where(nonempty, np.argmax(busy, axis=2), nz)
    wall = longest_runs(busy)[0] >= min_height
    foot = np.zeros((nx, ny), dtype=bool)
    for i in range(nx):
        for j in range(ny):
            near = low[max(i - reach, 0):i + reach + 1, max(j - reach, 0):j + reach + 1].min()
            foot[i, j] = wall[i, j] and low[i, j] - near < min_height
    feet = np.argwhere(foot)
    for i in range(nx):
        for j in range(ny):
            d2 = ((feet - [i, j]) ** 2).sum(axis=1)
            levels = {int(low[a, b]) for a, b in feet[d2 == d2.min()]}
            assert level[i, j] in levels, (i, j)          # the nearest foot (ties either way)
            assert lifted[i, j] == (nonempty[i, j] and low[i, j] - level[i, j] >= min_height)
    assert share == lifted.sum() / nonempty.sum()
    assert 3 <= lifted.sum() < nonempty.sum()
    for min_share in (0.0, share):
        out, laid = lay_missing_floor(busy, min_height, min_share, reach)
        added = out & ~busy
        assert laid == lifted.sum() == added.sum()
        np.testing.assert_array_equal(added.any(axis=2), lifted)
        i, j, z = np.nonzero(added)
        np.testing.assert_array_equal(z, level[i, j])
    out, laid = lay_missing_floor(busy, min_height, share + 0.01, reach)
    assert laid == 0 and out is busy


# --- walls alone: a floor laid inside the walls ------------------------------------------------

@pytest.mark.parametrize('yaw_deg', [0.0, 17.0])
def test_enclosed_stacks_match_brute_force_rays(yaw_deg):
    rng = np.random.default_rng(int(yaw_deg))
    wall = rng.random((13, 10)) < 0.12
    wall[2:11, 2] = wall[2:11, 8] = wall[2, 2:9] = wall[10, 2:9] = True
    dom1 = np.array([np.cos(np.radians(yaw_deg)), np.sin(np.radians(yaw_deg)), 0.0])
    hits = np.zeros(wall.shape, dtype=int)
    for k in range(16):
        a = np.radians(yaw_deg) + 2 * np.pi * k / 16
        d = np.array([np.cos(a), np.sin(a), 0.0])
        hits += brute_force_busy_along(wall[:, :, None], d)[:, :, 0]
    for share in (0.75, 0.5, 1.0):
        np.testing.assert_array_equal(enclosed_stacks(wall, dom1, hit_share=share),
                                      (hits >= share * 16) & ~wall)


def test_a_door_and_a_window_keep_a_room_enclosed_and_the_outside_is_not():
    # an L-shaped building (x, y in cells): room A 5-25 x 5-15, room B 5-15 x 15-25 above its
    # west half, a door between them, a door and a window to the outside; the notch
    # 15-25 x 15-25 lies outside
    wall = np.zeros((31, 31), dtype=bool)
    wall[5:26, 5] = wall[5:26, 15] = wall[5, 5:26] = wall[25, 5:16] = True
    wall[15, 15:26] = wall[5:16, 25] = True
    wall[8:11, 15] = False                      # the door between A and B
    wall[25, 8:11] = False                      # the door to the outside
    wall[18:22, 5] = False                      # the window
    enclosed = enclosed_stacks(wall, np.array([1.0, 0.0, 0.0]))
    inside = np.zeros_like(wall)
    inside[6:25, 6:15] = inside[6:15, 16:25] = True
    building = inside | wall
    building[8:11, 15] = building[25, 8:11] = building[18:22, 5] = True
    assert not enclosed[~building].any()        # around the building and in its notch
    near_opening = np.zeros_like(wall)
    near_opening[20:26, 6:13] = near_opening[16:24, 5:10] = True   # within 4 cells
    assert enclosed[inside & ~near_opening].all()
    assert enclosed[inside].mean() > 0.9


def test_a_floor_is_laid_inside_walls_with_neither_floor_nor_ceiling():
    # the two rooms cut to a band of heights: their stacks are empty but for the desk and
    # the door's lintel (12 of the 165 stacks the walls enclose)
    busy = _floorless_rooms(ceiling=False)
    level, enclosed, share = _floor_inside_walls(busy, 6, 4, X, 4)
    inside = np.zeros(busy.shape[:2], dtype=bool)
    inside[1:20, 1:10] = True
    inside[10, :4] = inside[10, 7:] = False     # the dividing wall, but for its door
    np.testing.assert_array_equal(enclosed, inside)
    assert share == (165 - 12) / 165
    out, laid = lay_floor_inside_walls(busy, 6, X, min_share=0.5, reach=4, max_gap=4)
    added = out & ~busy
    assert laid == added.sum() == 165           # under the desk (z = 3) and the lintel too
    np.testing.assert_array_equal(added[:, :, 0], inside)   # at the walls' feet
    assert not added[:, :, 1:].any()
    out, laid = lay_floor_inside_walls(busy, 6, X, min_share=share + 0.01, reach=4,
                                        max_gap=4)
    assert laid == 0 and out is busy


def test_no_floor_is_laid_inside_walls_under_a_floor_or_a_ceiling():
    with_ceiling = _floorless_rooms()             # no floor, but the ceiling is there
    with_floor = _floorless_rooms(ceiling=False)
    with_floor[:, :, 0] = True
    with_floor[12:19, 2:9, 0] = False             # a floor hole (shadow)
    for busy, empty in ((with_ceiling, 0), (with_floor, 49)):
        assert _floor_inside_walls(busy, 6, 4, X, 4)[2] == empty / 165
        out, laid = lay_floor_inside_walls(busy, 6, X, min_share=0.5, reach=4, max_gap=4)
        assert laid == 0 and out is busy
    for min_height in (0, 12):                    # off, or no run that tall (no wall)
        out, laid = lay_floor_inside_walls(_floorless_rooms(ceiling=False), min_height, X,
                                           min_share=0.5, reach=4, max_gap=4)
        assert laid == 0


def test_the_floor_inside_walls_needs_few_normals_facing_up_too():
    # lay_floors opens the walls-alone step only for a cloud with under 12 % of its normals
    # facing up (directions.UP_MIN_SHARE): an empty share over the gate alone is not enough
    busy = _floorless_rooms(ceiling=False)
    params = SegmentationParams()               # 0.18 m voxels: walls of 1 m = 6 layers
    laid = lay_floors(busy, X, UP_MIN_SHARE - 0.01, params)
    assert (laid.busy & ~busy)[:, :, 0].sum() == 165
    assert (laid.inside_walls, laid.missing_floor) == (165, 0)   # the counts it reports
    same = lay_floors(busy, X, UP_MIN_SHARE, params)
    assert same.busy is busy and (same.inside_walls, same.missing_floor) == (0, 0)
    assert lay_floors(busy, X, 0.0, SegmentationParams(missing_floor_min_height=0.0)).busy is busy


def test_sparse_walls_still_enclose_a_band():
    # a thinned band samples each wall with gaps: no busy run of 1 m is left, but short gaps
    # do not break a wall, and the rooms inside them still get their floor at the walls' feet
    busy = _floorless_rooms(ceiling=False)
    busy[:, :, 1::2] = False
    assert longest_runs(busy)[0].max() == 1
    out, laid = lay_floor_inside_walls(busy, 6, X, min_share=0.5, reach=4, max_gap=4)
    assert laid == 165
    assert (np.argwhere(out & ~busy)[:, 2] == 0).all()


def test_close_short_gaps_brute_force():
    rng = np.random.default_rng(3)
    busy = rng.random((7, 6, 15)) < 0.25
    for max_gap in (0, 1, 3, 6):
        out = close_short_gaps(busy, max_gap)
        for i in range(7):
            for j in range(6):
                z = np.flatnonzero(busy[i, j])
                want = busy[i, j].copy()
                for a, b in zip(z[:-1], z[1:]):
                    if b - a - 1 <= max_gap:
                        want[a:b] = True
                np.testing.assert_array_equal(out[i, j], want)
    # a wall sampled every other layer is a wall; floor and ceiling 8 apart are not
    column = np.zeros((1, 1, 12), dtype=bool)
    column[0, 0, 0:10:2] = True
    assert wall_stacks(column, 6, 4)[0, 0] and not wall_stacks(column, 6, 0)[0, 0]
    column[:] = False
    column[0, 0, [1, 10]] = True
    assert not wall_stacks(column, 6, 4)[0, 0] and wall_stacks(column, 6, 8)[0, 0]
