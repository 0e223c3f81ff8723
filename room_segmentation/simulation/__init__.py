"""Building simulator with a ground-truth room id per point (issue 3, part 1).

Quick use::

    from room_segmentation.simulation import make_demo_building, office_building, simulate
    points, gt = make_demo_building(seed=0)
    scan = simulate(office_building(seed=3, n_north=2, n_south=1, yaw_deg=27, sloped=True,
                                    slant_deg=35, clutter='heavy'), seed=3)
    scan.points, scan.gt_labels, scan.gt_raster(0.05)

A :class:`Layout` is a partition of the floor plan into room polygons along wall centre lines,
plus doors, windows and furniture; :func:`simulate` builds its triangle mesh and scans it
(physical ray casting by default).  Ground truth: room id per point, -1 where no room.
"""

from .buildings import CLUTTER_LEVELS, furnish, office_building, two_room_layout
from .geometry import TriangleMesh
from .layout import Ceiling, Furniture, Layout, Opening, Room, build_mesh
from .scanner import ScannerModel
from .simulate import SimulatedScan, place_scanners, simulate

__all__ = [
    'CLUTTER_LEVELS', 'Ceiling', 'Furniture', 'Layout', 'Opening', 'Room', 'ScannerModel',
    'SimulatedScan', 'TriangleMesh', 'build_mesh', 'demo_layout', 'furnish',
    'make_demo_building', 'office_building', 'place_scanners', 'simulate', 'two_room_layout',
]


def demo_layout(seed: int = 0) -> Layout:
    """The demo building: 5 rooms around a corridor (6 ground-truth rooms), furnished."""
    return office_building(seed=seed, n_north=3, n_south=2, clutter='normal')


def make_demo_building(seed: int = 0, n_points: int = 300_000):
    """A furnished 5-room building with a corridor, ray-cast from one to three tripods per room.

    Parameters
    ----------
    seed : int
        Seeds both the layout and the scan.
    n_points : int
        Approximate number of points.

    Returns
    -------
    points : (N, 3) float64 [m]
        z up, N about ``n_points``.
    gt_labels : (N,) int32
        Ground-truth room id per point (0 = corridor, 1..5 = rooms), -1 for points in no room
        (door jambs, outside seen through windows).
    """
    scan = simulate(demo_layout(seed), seed=seed, n_points=n_points)
    return scan.points, scan.gt_labels
