"""§3.2 anisotropic potential field and the 2D PF map, against O(N^2) brute force."""

import numpy as np
import pytest

from room_segmentation.core.potential_field import (
    anisotropic_potential_field,
    isotropic_potential_field,
    pf_map_2d,
)


def random_grid(seed, shape=(7, 6, 8), density=0.12):
    rng = np.random.default_rng(seed)
    busy = rng.random(shape) < density
    interior = ~busy & (rng.random(shape) < 0.7)
    return busy, interior


def brute_force_pf(busy, interior, s, upper_half_space, virtual_ceiling=False):
    """min over busy voxels (with z' >= z if ``upper_half_space``) of the centre distance [m].

    ``virtual_ceiling`` adds a busy layer z = nz just above the grid.
    """
    if virtual_ceiling:
        busy = np.concatenate([busy, np.ones(busy.shape[:2] + (1,), dtype=bool)], axis=2)
    b = np.argwhere(busy).astype(np.float64)
    out = np.full(interior.shape, np.nan)
    for v in np.argwhere(interior):
        cand = b[b[:, 2] >= v[2]] if upper_half_space else b
        out[tuple(v)] = np.sqrt(((cand - v) ** 2).sum(axis=1)).min() * s if len(cand) else np.inf
    return out


@pytest.mark.parametrize('virtual_ceiling', [False, True])
@pytest.mark.parametrize('seed', range(5))
def test_anisotropic_pf_equals_brute_force(seed, virtual_ceiling):
    busy, interior = random_grid(seed, density=0.03 + 0.03 * seed)
    s = 0.18
    pf = anisotropic_potential_field(busy, interior, s, virtual_ceiling=virtual_ceiling)
    assert pf.dtype == np.float32 and pf.shape == busy.shape
    want = brute_force_pf(busy, interior, s, upper_half_space=True,
                          virtual_ceiling=virtual_ceiling)
    np.testing.assert_array_equal(np.isnan(pf), ~interior)
    np.testing.assert_array_equal(np.isinf(pf), np.isinf(want))
    ok = np.isfinite(want)
    np.testing.assert_allclose(pf[ok], want[ok], rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize('seed', range(4))
def test_isotropic_pf_equals_brute_force(seed):
    busy, interior = random_grid(100 + seed, density=0.1)
    s = 0.25
    pf = isotropic_potential_field(busy, interior, s)
    want = brute_force_pf(busy, interior, s, upper_half_space=False)
    np.testing.assert_array_equal(np.isnan(pf), ~interior)
    np.testing.assert_allclose(pf[interior], want[interior], rtol=1e-6, atol=1e-6)


def test_anisotropic_pf_ignores_clutter_below():
    # a room 1 voxel above the floor with a table: the table does not lower the PF above it
    busy = np.zeros((9, 9, 6), dtype=bool)
    busy[:, :, 0] = busy[:, :, 5] = True
    busy[0, :, :] = busy[-1, :, :] = busy[:, 0, :] = busy[:, -1, :] = True
    interior = ~busy
    no_table = anisotropic_potential_field(busy, interior, 0.2)
    busy_t = busy.copy()
    busy_t[3:6, 3:6, 2] = True                    # table top at z = 2
    pf = anisotropic_potential_field(busy_t, interior & ~busy_t, 0.2)
    np.testing.assert_allclose(pf[:, :, 3:5], no_table[:, :, 3:5])
    # the isotropic field is lowered right above the table
    iso = isotropic_potential_field(busy_t, interior & ~busy_t, 0.2)
    assert iso[4, 4, 3] == pytest.approx(0.2)
    assert pf[4, 4, 3] == pytest.approx(0.4)     # the ceiling (z=5) is 2 voxels up


def test_pf_is_inf_without_busy_voxels_above():
    busy = np.zeros((3, 3, 4), dtype=bool)
    busy[:, :, 0] = True
    interior = ~busy
    pf = anisotropic_potential_field(busy, interior, 0.5, virtual_ceiling=False)
    assert np.isinf(pf[interior]).all()
    # the virtual ceiling (layer z = 4) bounds it by the height to the top of the grid
    pf = anisotropic_potential_field(busy, interior, 0.5)
    np.testing.assert_allclose(pf[0, 0, 1:], [1.5, 1.0, 0.5])
    assert np.isinf(isotropic_potential_field(np.zeros_like(busy), interior, 0.5)[interior]).all()


def test_pf_map_2d_is_the_stack_maximum_with_nan_outside():
    pf = np.full((3, 2, 4), np.nan, dtype=np.float32)
    pf[0, 0, :] = [0.1, 0.5, 0.3, np.nan]
    pf[1, 0, 2] = 0.7
    pf[2, 1, 1:3] = [0.2, 0.25]
    m = pf_map_2d(pf)
    assert m.dtype == np.float32 and m.shape == (3, 2)
    np.testing.assert_allclose(m, [[0.5, np.nan], [0.7, np.nan], [np.nan, 0.25]])


def test_pf_map_2d_caps_infinite_values_at_the_largest_finite():
    pf = np.full((2, 2, 2), np.nan, dtype=np.float32)
    pf[0, 0] = [0.4, 0.2]
    pf[0, 1] = [np.inf, 0.1]
    pf[1, 0] = [0.9, np.nan]
    m = pf_map_2d(pf)
    np.testing.assert_allclose(m, [[0.4, 0.9], [0.9, np.nan]])


def test_pf_map_2d_random_brute_force():
    busy, interior = random_grid(9)
    busy[:, :, -1] = False                        # nothing busy in the top layer: PF = inf
    interior[:2, :, -1] = True
    pf = anisotropic_potential_field(busy, interior, 0.18, virtual_ceiling=False)
    assert np.isinf(pf[:2, :, -1]).all()
    m = pf_map_2d(pf)
    finite_max = np.nanmax(np.where(np.isinf(pf), np.nan, pf).max(axis=2, initial=-1,
                                                                  where=~np.isnan(pf)))
    for i, j in np.ndindex(m.shape):
        col = pf[i, j][interior[i, j]]
        if len(col) == 0:
            assert np.isnan(m[i, j])
        elif np.isinf(col).any():
            assert m[i, j] == pytest.approx(finite_max)
        else:
            assert m[i, j] == col.max()
