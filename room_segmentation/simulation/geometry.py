"""2D polygon helpers and a small triangle-mesh builder for the building simulator.

Polygons are ``(K, 2)`` float arrays of vertices [m] in counter-clockwise order, not closed
(the last vertex is not repeated).  Every triangle of a :class:`MeshBuilder` carries an
*owner*: the ground-truth room id of the surface (-1 = in no room, e.g. the exterior facade).
"""

from __future__ import annotations

from dataclasses import dataclass

from matplotlib.path import Path
import numpy as np

from ..core.outlines import ring_area as signed_area  # [m2] of a (K, 2) polygon, + if CCW

_EPS = 1e-9


def as_ccw(polygon: np.ndarray) -> np.ndarray:
    """``polygon`` : (K, 2) as a float64 array in counter-clockwise order."""
    p = np.asarray(polygon, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 3:
        raise ValueError(f'a polygon needs (K>=3, 2) vertices, got shape {p.shape}')
    return p if signed_area(p) > 0 else p[::-1].copy()


def centroid(polygon: np.ndarray) -> np.ndarray:
    """Area centroid (2,) [m] of ``polygon`` : (K, 2)."""
    p = as_ccw(polygon)
    q = np.roll(p, -1, axis=0)
    cross = p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]
    area = cross.sum() / 2.0
    return np.array([((p[:, 0] + q[:, 0]) * cross).sum(),
                     ((p[:, 1] + q[:, 1]) * cross).sum()]) / (6.0 * area)


def offset_polygon(polygon: np.ndarray, distance: float) -> np.ndarray:
    """Move every edge of ``polygon`` : (K, 2) inward by ``distance`` [m] (< 0: outward).

    Each vertex becomes the intersection of its two offset edges (a mitred offset); valid for
    simple polygons whose edges are longer than ``2 * |distance|``.
    """
    p = as_ccw(polygon)
    d = np.roll(p, -1, axis=0) - p
    length = np.linalg.norm(d, axis=1, keepdims=True)
    if np.any(length < _EPS):
        raise ValueError('polygon has a zero-length edge')
    u = d / length
    n = np.stack([-u[:, 1], u[:, 0]], axis=1)          # inward (left) normal of a CCW polygon
    a = p + distance * n                                 # a point on each offset edge
    out = np.empty_like(p)
    for i in range(len(p)):
        j = i - 1                                        # previous edge ends at vertex i
        cross = u[j, 0] * u[i, 1] - u[j, 1] * u[i, 0]
        if abs(cross) < 1e-9:                            # collinear edges
            out[i] = p[i] + distance * n[i]
            continue
        diff = a[i] - a[j]
        t = (diff[0] * u[i, 1] - diff[1] * u[i, 0]) / cross
        out[i] = a[j] + t * u[j]
    return out


def points_in_polygon(xy: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Boolean (M,) mask of points ``xy`` : (M, 2) [m] strictly inside ``polygon``."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    if len(xy) == 0:
        return np.zeros(0, dtype=bool)
    return Path(as_ccw(polygon)).contains_points(xy)


def distance_to_boundary(xy: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Distance (M,) [m] from each point ``xy`` : (M, 2) to the nearest edge of ``polygon``."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    p = as_ccw(polygon)
    a = p[None, :, :]
    b = np.roll(p, -1, axis=0)[None, :, :]
    ab = b - a
    t = np.clip(((xy[:, None, :] - a) * ab).sum(-1) / (ab * ab).sum(-1), 0.0, 1.0)
    closest = a + t[..., None] * ab
    return np.linalg.norm(xy[:, None, :] - closest, axis=-1).min(axis=1)


def triangulate_polygon(polygon: np.ndarray) -> np.ndarray:
    """Ear-clipping triangulation of a simple polygon : (K, 2) -> (K-2, 3) vertex indices.

    Indices refer to the counter-clockwise copy returned by :func:`as_ccw` when the input
    was clockwise, i.e. to ``as_ccw(polygon)``.
    """
    p = as_ccw(polygon)
    remaining = list(range(len(p)))
    triangles: list[tuple[int, int, int]] = []
    guard = 0
    while len(remaining) > 3 and guard < 10 * len(p) ** 2:
        guard += 1
        ear = _find_ear(p, remaining)
        if ear is None:                                  # only degenerate (collinear) left
            ear = _most_collinear(p, remaining)
            del remaining[ear]
            continue
        k = len(remaining)
        triangles.append((remaining[(ear - 1) % k], remaining[ear], remaining[(ear + 1) % k]))
        del remaining[ear]
    if len(remaining) == 3:
        triangles.append(tuple(remaining))
    return np.asarray(triangles, dtype=np.int64).reshape(-1, 3)


def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))


def _find_ear(p: np.ndarray, remaining: list[int]) -> int | None:
    k = len(remaining)
    for e in range(k):
        i0, i1, i2 = remaining[(e - 1) % k], remaining[e], remaining[(e + 1) % k]
        a, b, c = p[i0], p[i1], p[i2]
        if _cross(a, b, c) <= 1e-12:
            continue
        inside = False
        for j in remaining:
            if j in (i0, i1, i2):
                continue
            q = p[j]
            if _cross(a, b, q) >= -1e-12 and _cross(b, c, q) >= -1e-12 and \
                    _cross(c, a, q) >= -1e-12:
                inside = True
                break
        if not inside:
            return e
    return None


def _most_collinear(p: np.ndarray, remaining: list[int]) -> int:
    k = len(remaining)
    scores = [abs(_cross(p[remaining[(e - 1) % k]], p[remaining[e]], p[remaining[(e + 1) % k]]))
              for e in range(k)]
    return int(np.argmin(scores))


@dataclass
class TriangleMesh:
    """A triangle soup with one ground-truth owner per triangle.

    Attributes
    ----------
    vertices : (V, 3) float64 [m]
    triangles : (T, 3) int64
        Vertex indices.
    owner : (T,) int32
        Ground-truth room id of each triangle, -1 = in no room.
    """

    vertices: np.ndarray
    triangles: np.ndarray
    owner: np.ndarray

    def areas(self) -> np.ndarray:
        """Area (T,) [m2] of each triangle."""
        v = self.vertices[self.triangles]
        return 0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1)


class MeshBuilder:
    """Accumulates quads, boxes and horizontal polygons into one :class:`TriangleMesh`."""

    def __init__(self) -> None:
        self._vertices: list[np.ndarray] = []
        self._triangles: list[np.ndarray] = []
        self._owner: list[np.ndarray] = []
        self._count = 0

    def add(self, vertices: np.ndarray, triangles: np.ndarray, owner: int) -> None:
        """Add ``vertices`` : (V, 3) [m] and ``triangles`` : (T, 3) local indices, one owner."""
        vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
        triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
        if len(triangles) == 0:
            return
        self._vertices.append(vertices)
        self._triangles.append(triangles + self._count)
        self._owner.append(np.full(len(triangles), owner, dtype=np.int32))
        self._count += len(vertices)

    def add_quad(self, corners: np.ndarray, owner: int) -> None:
        """Add a planar quad given by its 4 corners : (4, 3) [m] in cyclic order."""
        corners = np.asarray(corners, dtype=np.float64)
        if _quad_area(corners) < 1e-8:
            return
        self.add(corners, [[0, 1, 2], [0, 2, 3]], owner)

    def add_box(self, centre_xy: np.ndarray, size: np.ndarray, z0: float, yaw: float,
                owner: int) -> None:
        """Add a closed box: footprint centre (2,) [m], size (sx, sy, sz) [m], bottom z0 [m].

        ``yaw`` [rad] turns the box about the vertical axis.
        """
        sx, sy, sz = (float(v) for v in size)
        if min(sx, sy, sz) <= 0.0:
            return
        c, s = np.cos(yaw), np.sin(yaw)
        local = np.array([[-sx, -sy], [sx, -sy], [sx, sy], [-sx, sy]]) / 2.0
        xy = local @ np.array([[c, s], [-s, c]]) + np.asarray(centre_xy, dtype=np.float64)
        bottom = np.column_stack([xy, np.full(4, z0)])
        top = np.column_stack([xy, np.full(4, z0 + sz)])
        vertices = np.vstack([bottom, top])
        faces = [[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7]]
        for i in range(4):
            j = (i + 1) % 4
            faces += [[i, j, j + 4], [i, j + 4, i + 4]]
        self.add(vertices, faces, owner)

    def add_horizontal_polygon(self, polygon: np.ndarray, z_of_xy, owner: int) -> None:
        """Add a polygon : (K, 2) [m] lifted to ``z_of_xy((K, 2)) -> (K,)`` [m] (planar)."""
        p = as_ccw(polygon)
        tri = triangulate_polygon(p)
        self.add(np.column_stack([p, z_of_xy(p)]), tri, owner)

    def build(self) -> TriangleMesh:
        """The accumulated :class:`TriangleMesh`."""
        if not self._triangles:
            return TriangleMesh(np.zeros((0, 3)), np.zeros((0, 3), np.int64),
                                np.zeros(0, np.int32))
        return TriangleMesh(np.vstack(self._vertices), np.vstack(self._triangles),
                            np.concatenate(self._owner))


def _quad_area(c: np.ndarray) -> float:
    return 0.5 * float(np.linalg.norm(np.cross(c[2] - c[0], c[3] - c[1])))
