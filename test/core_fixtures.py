"""Seeded synthetic inputs shared by the core tests (test_core_*.py).

Everything here is built by hand so that the right answer is known exactly: busy-voxel shells,
two rooms joined by a door (as a voxel grid and as a point cloud of its surfaces), and planar
wall patches at chosen yaw angles.
"""

from __future__ import annotations

import numpy as np


def box_shell(shape, lo, hi, *, floor=True, ceiling=True, walls=('x-', 'x+', 'y-', 'y+')):
    """Busy voxels of a box's floor, ceiling and walls inside an otherwise free grid.

    Parameters
    ----------
    shape : tuple of 3 int
        Grid shape (nx, ny, nz).
    lo, hi : tuple of 3 int
        Inclusive voxel indices of the shell's corners; the walls are the planes x = lo[0],
        x = hi[0], y = lo[1], y = hi[1], the floor z = lo[2] and the ceiling z = hi[2].
    floor, ceiling : bool
        Whether to include the floor / ceiling plane.
    walls : sequence of {'x-', 'x+', 'y-', 'y+'}
        Which walls to include.

    Returns
    -------
    busy : (nx, ny, nz) bool ndarray
    inside : (nx, ny, nz) bool ndarray
        The voxels strictly inside the shell.
    """
    busy = np.zeros(shape, dtype=bool)
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    xs, ys, zs = slice(x0, x1 + 1), slice(y0, y1 + 1), slice(z0, z1 + 1)
    if floor:
        busy[xs, ys, z0] = True
    if ceiling:
        busy[xs, ys, z1] = True
    planes = {'x-': (x0, ys), 'x+': (x1, ys)}
    for name, (x, sl) in planes.items():
        if name in walls:
            busy[x, sl, zs] = True
    for name, y in (('y-', y0), ('y+', y1)):
        if name in walls:
            busy[xs, y, zs] = True
    inside = np.zeros(shape, dtype=bool)
    inside[x0 + 1:x1, y0 + 1:y1, z0 + 1:z1] = True
    return busy, inside


def two_room_grid(nx=21, ny=11, nz=8, wall_x=10, door_y=(4, 7), door_top=5):
    """Busy voxels of two rooms side by side along x, joined by a door in the wall x = wall_x.

    Returns
    -------
    busy : (nx, ny, nz) bool ndarray
        Floor z = 0, ceiling z = nz - 1, outer walls on the grid border, the dividing wall at
        x = wall_x with a door opening y in [door_y[0], door_y[1]), z in [1, door_top).
    """
    busy, _ = box_shell((nx, ny, nz), (0, 0, 0), (nx - 1, ny - 1, nz - 1))
    busy[wall_x, :, :] = True
    busy[wall_x, door_y[0]:door_y[1], 1:door_top] = False
    return busy


def _grid_on_rectangle(origin, u, v, step, rng, jitter):
    """Points on the rectangle origin + a u + b v (a, b in [0, 1]) about ``step`` apart."""
    nu = max(2, int(np.ceil(np.linalg.norm(u) / step)) + 1)
    nv = max(2, int(np.ceil(np.linalg.norm(v) / step)) + 1)
    a, b = np.meshgrid(np.linspace(0.0, 1.0, nu), np.linspace(0.0, 1.0, nv), indexing='ij')
    pts = origin + a.reshape(-1, 1) * u + b.reshape(-1, 1) * v
    return pts + rng.normal(0.0, jitter, pts.shape)


def wall_patches(yaw_deg, offsets, length, height, step=0.05, jitter=0.003, rng=None):
    """Vertical planar patches whose normal has yaw ``yaw_deg``, one per offset along it.

    Parameters
    ----------
    yaw_deg : float [deg]
        Direction of the normal in the x/y plane.
    offsets : sequence of float [m]
        Signed distance of each patch from the origin along the normal.
    length, height : float [m]
        Patch size along the wall and along z.
    step : float [m]
        Point spacing.
    jitter : float [m]
        Gaussian noise added to every coordinate.
    rng : numpy.random.Generator, optional

    Returns
    -------
    (N, 3) float ndarray [m]
    """
    rng = rng or np.random.default_rng(0)
    t = np.radians(yaw_deg)
    normal = np.array([np.cos(t), np.sin(t), 0.0])
    along = np.array([-np.sin(t), np.cos(t), 0.0])
    up = np.array([0.0, 0.0, height])
    parts = [_grid_on_rectangle(off * normal - 0.5 * length * along, length * along, up, step,
                                rng, jitter) for off in offsets]
    return np.concatenate(parts)


def two_room_cloud(seed=0, step=0.05, jitter=0.005):
    """Point cloud of the surfaces of two 4 x 3 x 2.5 m rooms joined by a 0.9 x 2 m door.

    Room A spans x in [0, 4], room B x in [4, 8], both y in [0, 3], z in [0, 2.5]. The door
    is in the wall x = 4 at y in [1.05, 1.95], z in [0, 2]. The walls are thin single surfaces
    sampled on both sides.

    Returns
    -------
    points : (N, 3) float ndarray [m]
    room : (N,) int ndarray
        0 for points with x < 4 - 0.1, 1 for x > 4 + 0.1, -1 for the dividing wall.
    """
    rng = np.random.default_rng(seed)
    ex, ey, ez = np.eye(3)
    length, width, height = 8.0, 3.0, 2.5
    o = np.zeros(3)
    parts = [
        _grid_on_rectangle(o, length * ex, width * ey, step, rng, jitter),            # floor
        _grid_on_rectangle(o + height * ez, length * ex, width * ey, step, rng, jitter),  # ceil
        _grid_on_rectangle(o, length * ex, height * ez, step, rng, jitter),            # y = 0
        _grid_on_rectangle(o + width * ey, length * ex, height * ez, step, rng, jitter),
        _grid_on_rectangle(o, width * ey, height * ez, step, rng, jitter),             # x = 0
        _grid_on_rectangle(o + length * ex, width * ey, height * ez, step, rng, jitter),
    ]
    # dividing wall x = 4 with a door y in [1.05, 1.95], z in [0, 2]
    wall = _grid_on_rectangle(o + 4.0 * ex, width * ey, height * ez, step, rng, jitter)
    in_door = (wall[:, 1] > 1.05) & (wall[:, 1] < 1.95) & (wall[:, 2] < 2.0)
    parts.append(wall[~in_door])
    points = np.concatenate(parts)
    room = np.where(points[:, 0] < 3.9, 0, np.where(points[:, 0] > 4.1, 1, -1))
    return points, room


def box_surfaces(lo, hi, rng, step=0.1, faces=('floor', 'ceiling', 'walls')):
    """Points on the faces of the box [lo, hi] (floor = z lo, ceiling = z hi, four walls)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    ex, ey, ez = np.diag(hi - lo)
    parts = []
    if 'floor' in faces:
        parts.append(_grid_on_rectangle(lo, ex, ey, step, rng, 0.005))
    if 'ceiling' in faces:
        parts.append(_grid_on_rectangle(lo + ez, ex, ey, step, rng, 0.005))
    if 'walls' in faces:
        for origin, u in ((lo, ex), (lo + ey, ex), (lo, ey), (lo + ex, ey)):
            parts.append(_grid_on_rectangle(origin, u, ez, step, rng, 0.005))
    return np.vstack(parts)



def map_segmentation(grid, room_map, rooms):
    """A Segmentation holding only a room map and its rooms (the 2D outputs' tests).

    ``grid`` : VoxelGrid, ``room_map`` : (nx, ny) int, ``rooms`` : list of Room; the 3D
    fields are empty.
    """
    from room_segmentation.core import Segmentation

    room_map = np.asarray(room_map)
    return Segmentation(labels=np.zeros(0, np.int32), grid=grid,
                        pf_map=np.zeros(room_map.shape, np.float32), room_map=room_map,
                        rooms=list(rooms), dominant_directions=np.eye(2, 3),
                        interior_mask=np.zeros(room_map.shape + (1,), bool),
                        busy=np.zeros(room_map.shape + (1,), bool),
                        potential_field=np.zeros(room_map.shape + (1,), np.float32))
