"""§3.1 vertical morphology (the busy-free-busy-free-busy pattern along z) and open wall tops."""

from core_fixtures import box_shell
import numpy as np
import pytest

from room_segmentation.core.free_space import (
    busy_runs,
    extend_open_wall_tops,
    longest_runs,
    vertical_morphology,
    wall_line_lengths,
)


def stack(pattern):
    """A (1, 1, nz) grid from a string such as '1101' (1 = busy), z upwards."""
    return np.array([c == '1' for c in pattern], dtype=bool).reshape(1, 1, -1)


def as_string(grid):
    return ''.join('1' if v else '0' for v in grid.ravel())


@pytest.mark.parametrize('before, after', [
    ('10101', '10001'),                 # the paper's pattern: the central busy voxel is freed
    ('1001110001', '1000000001'),       # central run of any length
    ('1101011011', '1100000011'),       # two central runs
    ('0010010100', '0010000100'),       # free margins below and above do not matter
    ('101', '101'),                     # busy-free-busy: floor and ceiling stay
    ('11111', '11111'),                 # solid wall
    ('00000', '00000'),
    ('10000', '10000'),
    ('0110', '0110'),
])
def test_pattern_along_z(before, after):
    assert as_string(vertical_morphology(stack(before))) == after


@pytest.mark.parametrize('max_run, after', [
    (0, '100000000000001'),
    (1, '100111001100001'),
    (2, '100111000000001'),
    (3, '100000000000001'),
])
def test_max_run_limits_the_freed_run_length(max_run, after):
    before = '100111001101001'
    assert as_string(vertical_morphology(stack(before), max_run)) == after


def test_stacks_are_independent_brute_force():
    rng = np.random.default_rng(3)
    busy = rng.random((6, 5, 12)) < 0.45
    for max_run in (0, 1, 2):
        out = vertical_morphology(busy, max_run)
        for i in range(6):
            for j in range(5):
                col = busy[i, j]
                expected = col.copy()
                runs = _runs(col)
                for start, stop in runs[1:-1]:
                    if max_run == 0 or stop - start <= max_run:
                        expected[start:stop] = False
                np.testing.assert_array_equal(out[i, j], expected, err_msg=f'stack {i},{j}')


def _runs(col):
    """(start, stop) of each busy run of a 1D column, bottom up (independent of busy_runs)."""
    runs, start = [], None
    for z, v in enumerate(col):
        if v and start is None:
            start = z
        if not v and start is not None:
            runs.append((start, z))
            start = None
    if start is not None:
        runs.append((start, len(col)))
    return runs


def test_busy_runs_numbering():
    run_index, run_count = busy_runs(stack('0110100111'))
    np.testing.assert_array_equal(run_index.ravel(), [0, 1, 1, 0, 2, 0, 0, 3, 3, 3])
    assert run_count[0, 0] == 3


def test_a_wall_beside_a_table_is_kept():
    busy = np.zeros((3, 1, 7), dtype=bool)
    busy[:, :, 0] = busy[:, :, 6] = True       # floor, ceiling
    busy[0, :, :] = True                       # a wall, all the way up
    busy[1:, :, 3] = True                      # a table top next to it
    out = vertical_morphology(busy)
    assert out[0].all()
    assert not out[1:, :, 3].any()
    assert out[1:, :, 0].all() and out[1:, :, 6].all()


def test_longest_runs_length_and_top():
    length, top = longest_runs(stack('0110111010'))
    assert (length[0, 0], top[0, 0]) == (3, 6)
    length, top = longest_runs(stack('1101100000'))      # a tie: the higher run
    assert (length[0, 0], top[0, 0]) == (2, 4)
    length, top = longest_runs(stack('0000'))
    assert (length[0, 0], top[0, 0]) == (0, -1)


def test_an_open_wall_top_is_carried_to_the_top_of_the_grid():
    # a lidar at knee height saw the floor and the lower 1.3 m of a wall, and no ceiling
    busy = np.zeros((9, 7, 15), dtype=bool)
    busy[:, :, 0] = True
    busy[4, :, :8] = True
    out, carried = extend_open_wall_tops(busy, min_run=6)
    assert carried == 7
    assert out[4].all()
    np.testing.assert_array_equal(out[[0, 1, 2, 3, 5, 6, 7, 8]], busy[[0, 1, 2, 3, 5, 6, 7, 8]])
    # a run shorter than min_run (a desk, a sideboard) is not a wall
    for min_run in (9, 0):
        out, carried = extend_open_wall_tops(busy, min_run=min_run)
        assert carried == 0
        np.testing.assert_array_equal(out, busy)


def test_walls_and_partitions_under_a_scanned_ceiling_are_left_alone():
    # two rooms with walls up to the ceiling at z = 10; the grid goes higher (a taller room
    # elsewhere); a 1.3 m partition stands under the ceiling, and one wall meets a ceiling one
    # layer lower (a sloped ceiling)
    busy, _ = box_shell((21, 11, 15), (0, 0, 0), (20, 10, 10))
    busy[10, :, :10] = True                     # dividing wall up to the ceiling
    busy[5, 2:8, :8] = True                     # partition, ceiling above it
    busy[15:20, 1:10, 10] = False               # east room: its ceiling one layer lower ...
    busy[15:20, 1:10, 9] = True
    busy[20, :, 10] = False                     # ... and the east wall ends there
    out, carried = extend_open_wall_tops(busy, min_run=6)
    assert carried == 0
    np.testing.assert_array_equal(out, busy)


def test_a_few_open_tops_in_a_well_observed_scan_are_left_alone():
    # a terrestrial scan missed the top of one short stretch of wall and the ceiling next to
    # it: 3 of the 69 wall stacks have open tops
    busy, _ = box_shell((21, 11, 15), (0, 0, 0), (20, 10, 14))
    busy[10, :, :14] = True
    busy[10, 4:7, 9:] = False                   # the missed stretch of the dividing wall ...
    busy[8:13, 3:8, 14] = False                 # ... and of the ceiling on both sides of it
    out, carried = extend_open_wall_tops(busy, min_run=6, min_share=0.1)
    assert carried == 0
    np.testing.assert_array_equal(out, busy)
    out, carried = extend_open_wall_tops(busy, min_run=6, min_share=0.0)
    assert carried == 3
    assert out[10, 4:7, 9:].all()


def _robot_scan_of_two_rooms():
    """Busy voxels of two rooms split by a thin wall, as a low narrow-field lidar sees them.

    The lidar saw the floor and each wall up to layer 9 (1.8 m), no ceiling; the dividing
    wall at x = 10 is one stack thick, and its far face left a few hits in the stacks beside
    its top (x = 11, layer 9, every third stack along the wall), as a thin wall does whose
    face falls into the next column of voxels. A 0.8 m x 0.6 m cupboard stands in the east
    room with the same stray hits beside its top.
    """
    busy = np.zeros((31, 21, 15), dtype=bool)
    busy[:, :, 0] = True
    busy[[0, 30], :, :10] = True
    busy[:, [0, 20], :10] = True
    busy[10, :, :10] = True                     # the dividing wall, 21 stacks long
    busy[11, 1:20:3, 9] = True                  # stray hits on its far face
    busy[20:24, 8:11, :10] = True               # the cupboard
    busy[24, 9, 9] = True                       # a stray hit beside its top
    return busy


def test_a_long_wall_is_carried_up_past_stray_hits_beside_its_top():
    busy = _robot_scan_of_two_rooms()
    # without the line length the stray hits pass for the ceiling the wall meets: the
    # wall stacks next to them stay as they are, and the rooms join over them
    out, _ = extend_open_wall_tops(busy, min_run=6, min_share=0.1)
    assert not out[10, 1:20, 10:].all(axis=1).all()
    assert out[[0, 30], :, 10:].all()           # the outer walls' open tops are carried
    # with it the whole dividing wall is carried up (its line is 21 stacks long) ...
    out, carried = extend_open_wall_tops(busy, min_run=6, min_share=0.1, min_length=14)
    assert out[10, :, 10:].all()
    # ... and the cupboard, a line 4 stacks long, is carried as before: where its top is open
    # (x = 20, 21), not within two stacks of the stray hit
    assert out[20:22, 8:11, 10:].all()
    assert not out[22:24, 8:11, 10:].any()
    # the stray hits themselves are not walls and stay as they are
    np.testing.assert_array_equal(out[11, 1:20], busy[11, 1:20])
    # the gate still decides: a well-observed scan is left alone
    out, carried = extend_open_wall_tops(busy, min_run=6, min_share=0.9, min_length=14)
    assert carried == 0
    np.testing.assert_array_equal(out, busy)


def test_a_line_under_a_scanned_ceiling_is_left_alone_by_its_length():
    # the walls and the partition under a scanned ceiling (test above): covered, or meeting
    # the ceiling, whatever their length
    busy, _ = box_shell((21, 11, 15), (0, 0, 0), (20, 10, 10))
    busy[10, :, :10] = True
    busy[5, 2:8, :8] = True
    out, carried = extend_open_wall_tops(busy, min_run=6, min_share=0.0, min_length=3)
    assert carried == 0
    np.testing.assert_array_equal(out, busy)


@pytest.mark.parametrize('angle_deg', [0.0, 30.0, 45.0, 72.0, 90.0])
def test_wall_line_length_of_a_straight_wall_at_any_angle(angle_deg):
    # n cells in a row are n cells long in any direction (no Manhattan assumption)
    a = np.radians(angle_deg)
    wall = np.zeros((60, 60), dtype=bool)
    t = np.linspace(0.0, 30.0, 400)
    wall[np.round(10 + t * np.cos(a)).astype(int), np.round(10 + t * np.sin(a)).astype(int)] = True
    line, length = wall_line_lengths(wall)
    assert line.max() == 1
    assert length[1] == pytest.approx(31.0, abs=1.5)   # 30 cells between the ends, + 1


def test_wall_line_lengths_brute_force():
    rng = np.random.default_rng(5)
    wall = rng.random((40, 30)) < 0.25
    line, length = wall_line_lengths(wall)
    assert length[0] == 0.0
    assert (line > 0).sum() == wall.sum() and ((line > 0) == wall).all()
    for k in range(1, line.max() + 1):
        cells = np.argwhere(line == k).astype(np.float64)
        cov = np.cov(cells.T, bias=True) if len(cells) > 1 else np.zeros((2, 2))
        expected = np.sqrt(12.0 * np.linalg.eigvalsh(cov).max()) + 1.0
        assert length[k] == pytest.approx(expected, rel=1e-9, abs=1e-9)
    # the lines are the 8-connected components
    from scipy import ndimage
    ref, n = ndimage.label(wall, structure=np.ones((3, 3), dtype=bool))
    assert n == line.max()
    np.testing.assert_array_equal(ref, line)


def test_open_wall_tops_brute_force():
    rng = np.random.default_rng(3)
    nx, ny, nz = 12, 10, 12
    busy = np.zeros((nx, ny, nz), dtype=bool)
    busy[:, :, 0] = True
    for _ in range(14):                         # walls of random height
        i, j = rng.integers(0, nx), rng.integers(0, ny)
        busy[i, j, :rng.integers(2, nz)] = True
    busy |= rng.random(busy.shape) < 0.01
    min_run, reach = 4, 2
    out, carried = extend_open_wall_tops(busy, min_run, reach=reach)
    extended = (out != busy).any(axis=2)
    assert carried == extended.sum()
    assert 3 <= carried < (longest_runs(busy)[0] >= min_run).sum()  # both cases occur
    runs = {(i, j): _runs(busy[i, j]) for i in range(nx) for j in range(ny)}
    longest = {k: max(r, key=lambda ab: (ab[1] - ab[0], ab[1])) if r else None
               for k, r in runs.items()}
    is_wall = {k: r is not None and r[1] - r[0] >= min_run for k, r in longest.items()}
    for (i, j), run in longest.items():
        expected = busy[i, j].copy()
        if is_wall[i, j]:
            top = run[1] - 1
            covered = busy[i, j, top + 1:].any()
            meets = any(busy[a, b, max(top - 1, 0):top + 2].any()
                        for a in range(max(i - reach, 0), min(i + reach + 1, nx))
                        for b in range(max(j - reach, 0), min(j + reach + 1, ny))
                        if not is_wall[a, b])
            if not covered and not meets and top < nz - 1:
                expected[top + 1:] = True
        np.testing.assert_array_equal(out[i, j], expected, err_msg=f'stack {i},{j}')


def _lines_brute_force(wall):
    """{stack: length} of the 8-connected lines of wall stacks, by flood fill and eigvalsh."""
    left, length = set(zip(*np.nonzero(wall))), {}
    while left:
        todo, line = [left.pop()], []
        while todo:
            i, j = todo.pop()
            line.append((i, j))
            for n in [(i + a, j + b) for a in (-1, 0, 1) for b in (-1, 0, 1)]:
                if n in left:
                    left.remove(n)
                    todo.append(n)
        cells = np.array(line, dtype=np.float64)
        lam = np.linalg.eigvalsh(np.cov(cells.T, bias=True)).max() if len(line) > 1 else 0.0
        length.update({c: np.sqrt(12.0 * lam) + 1.0 for c in line})
    return length


def test_open_wall_tops_with_the_line_length_brute_force():
    rng = np.random.default_rng(11)
    nx, ny, nz = 24, 20, 12
    busy = np.zeros((nx, ny, nz), dtype=bool)
    busy[:, :, 0] = True
    for _ in range(8):                          # straight walls of random length and height
        i, j, n = rng.integers(0, nx), rng.integers(0, ny), rng.integers(1, 12)
        h = rng.integers(3, nz)
        if rng.random() < 0.5:
            busy[i:i + n, j, :h] = True
        else:
            busy[i, j:j + n, :h] = True
    busy |= rng.random(busy.shape) < 0.01      # stray hits, some beside the walls' tops
    min_run, reach, min_length = 4, 2, 6
    out, carried = extend_open_wall_tops(busy, min_run, reach=reach, min_length=min_length)
    base, _ = extend_open_wall_tops(busy, min_run, reach=reach)
    assert (out != base).any()                  # the line length carries more up
    length, top = longest_runs(busy)
    wall = length >= min_run
    line_length = _lines_brute_force(wall)
    for i in range(nx):
        for j in range(ny):
            expected = busy[i, j].copy()
            t = top[i, j]
            if wall[i, j] and not busy[i, j, t + 1:].any() and t < nz - 1:
                meets = any(busy[a, b, max(t - 1, 0):t + 2].any()
                            for a in range(max(i - reach, 0), min(i + reach + 1, nx))
                            for b in range(max(j - reach, 0), min(j + reach + 1, ny))
                            if not wall[a, b])
                if not meets or line_length[i, j] >= min_length:
                    expected[t + 1:] = True
            np.testing.assert_array_equal(out[i, j], expected, err_msg=f'stack {i},{j}')
    assert carried == (out != busy).any(axis=2).sum()
