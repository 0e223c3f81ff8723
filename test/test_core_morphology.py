"""§3.1 vertical morphology: the busy-free-busy-free-busy pattern along z."""

import numpy as np
import pytest

from room_segmentation.core.free_space import busy_runs, vertical_morphology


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
