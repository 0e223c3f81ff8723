"""§3.2 Anisotropic potential field and the 2D PF map (maximum over each vertical stack)."""

from __future__ import annotations

import numpy as np
from scipy import ndimage


def _layer_sq_distances(busy: np.ndarray, voxel_size: float) -> np.ndarray:
    """Squared in-plane distance [m2] from every voxel to the nearest busy voxel of its layer.

    Parameters
    ----------
    busy : (nx, ny, nz) bool ndarray
    voxel_size : float [m]

    Returns
    -------
    (nx, ny, nz) float64 ndarray
        ``inf`` in layers with no busy voxel.
    """
    nx, ny, nz = busy.shape
    out = np.full((nx, ny, nz), np.inf)
    for z in range(nz):
        layer = busy[:, :, z]
        if layer.any():
            out[:, :, z] = ndimage.distance_transform_edt(~layer, sampling=voxel_size) ** 2
    return out


def anisotropic_potential_field(busy: np.ndarray, interior: np.ndarray,
                                voxel_size: float, virtual_ceiling: bool = True) -> np.ndarray:
    """Distance from each interior free voxel to the closest busy voxel with z' >= z (§3.2).

    Exact Euclidean distance between voxel centres: for every layer z' the squared in-plane
    distance transform d2_z' is computed once, then ``PF(x, y, z)^2 = min_{z' >= z} d2_z'(x, y)
    + ((z' - z) s)^2``. Cost O(nz^2 nx ny) array operations, no per-voxel Python loop.

    Parameters
    ----------
    busy : (nx, ny, nz) bool ndarray
        Busy voxels (after the vertical morphology).
    interior : (nx, ny, nz) bool ndarray
        Interior free voxels; the field is computed there.
    voxel_size : float [m]
    virtual_ceiling : bool
        Count the layer just above the grid as busy, so a ceiling the scan missed (sparse
        data, §4.2) cannot make the field grow without bound; the field is then at most the
        height to the top of the bounding box.

    Returns
    -------
    (nx, ny, nz) float32 ndarray [m]
        The anisotropic PF; NaN outside ``interior``; ``inf`` where no busy voxel lies in the
        upper half-space (only without ``virtual_ceiling``).
    """
    nz = busy.shape[2]
    d2 = _layer_sq_distances(busy, voxel_size)
    if virtual_ceiling:
        d2 = np.concatenate([d2, np.zeros(busy.shape[:2] + (1,))], axis=2)
    pf = np.full(busy.shape, np.nan, dtype=np.float32)
    for z in range(nz):
        mask = interior[:, :, z]
        if not mask.any():
            continue
        best = d2[:, :, z][mask]
        for zp in range(z + 1, d2.shape[2]):
            dz2 = ((zp - z) * voxel_size) ** 2
            if dz2 >= best.max():
                break
            np.minimum(best, d2[:, :, zp][mask] + dz2, out=best)
        pf[:, :, z][mask] = np.sqrt(best)
    return pf


def isotropic_potential_field(busy: np.ndarray, interior: np.ndarray,
                              voxel_size: float) -> np.ndarray:
    """Distance from each interior free voxel to the closest busy voxel in any direction.

    The plain 3D potential field the paper argues against (§3.2); kept for the ablation.

    Parameters
    ----------
    busy : (nx, ny, nz) bool ndarray
    interior : (nx, ny, nz) bool ndarray
    voxel_size : float [m]

    Returns
    -------
    (nx, ny, nz) float32 ndarray [m]
        NaN outside ``interior``.
    """
    if busy.any():
        dist = ndimage.distance_transform_edt(~busy, sampling=voxel_size).astype(np.float32)
    else:
        dist = np.full(busy.shape, np.inf, dtype=np.float32)
    return np.where(interior, dist, np.float32(np.nan))


def pf_map_2d(potential_field: np.ndarray) -> np.ndarray:
    """The 2D PF map: the maximum PF over each vertical stack (§3.2, Fig. 1 bottom).

    Parameters
    ----------
    potential_field : (nx, ny, nz) float ndarray [m]
        NaN outside the interior.

    Returns
    -------
    (nx, ny) float32 ndarray [m]
        NaN for stacks without interior voxels. Infinite values (no busy voxel above) are
        replaced by the largest finite value of the map.
    """
    has = np.isfinite(potential_field) | np.isinf(potential_field)
    filled = np.where(has, potential_field, -np.inf)
    out = filled.max(axis=2)
    finite = np.isfinite(out)
    if np.isposinf(out).any():
        cap = out[finite].max() if finite.any() else 0.0
        out[np.isposinf(out)] = cap
    out[np.isneginf(out)] = np.nan
    return out.astype(np.float32)
