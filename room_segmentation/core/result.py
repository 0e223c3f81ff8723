"""The result objects every consumer (CLI, node, benchmark) reads; none re-derives them."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from .params import Interval, SegmentationParams

if TYPE_CHECKING:
    from .storeys import Storeys

QUERY_TOLERANCE = 0.3
"""Default reach [m] of a room query off the room map (the node's ``query_tolerance``)."""

OUTLINE_TOLERANCE = Interval(float, 0.0, 5.0)
"""Allowed simplification tolerance [m] of the room outlines (``--outline-tolerance``, the
node's ``outline_tolerance``; :meth:`Segmentation.room_outlines`); 0 = exact cell edges."""


class SegmentationError(ValueError):
    """The input cannot be segmented (empty, too few points, no interior, no room found).

    The message is one line meant for a user.
    """


class MultiStoreyError(SegmentationError):
    """A cloud of several storeys was given to a one-storey segmentation (``storey`` = -1).

    Attributes
    ----------
    storeys : Storeys
        The storeys found (floor heights and the heights that separate them).
    """

    def __init__(self, message: str, storeys: Storeys):
        super().__init__(message)
        self.storeys = storeys


@dataclass(frozen=True)
class VoxelGrid:
    """An axis-aligned voxel grid spanning the bounding box of the cloud (§3.1).

    Attributes
    ----------
    origin : (3,) ndarray [m]
        Corner (minimum x, y, z) of voxel (0, 0, 0).
    voxel_size : float [m]
        Edge length of a voxel.
    shape : tuple of 3 int
        Number of voxels along x, y, z.
    """

    origin: np.ndarray
    voxel_size: float
    shape: tuple[int, int, int]

    def centres(self, index: np.ndarray) -> np.ndarray:
        """Centres [m] of voxels ``index`` : (M, 3) int -> (M, 3) float."""
        return self.origin + (np.asarray(index, dtype=np.float64) + 0.5) * self.voxel_size

    def cell_centres_xy(self, ij: np.ndarray) -> np.ndarray:
        """Centres [m] of 2D cells ``ij`` : (M, 2) int -> (M, 2) float."""
        return self.origin[:2] + (np.asarray(ij, dtype=np.float64) + 0.5) * self.voxel_size

    def cell_of_xy(self, xy: np.ndarray) -> np.ndarray:
        """2D cell indices (M, 2) int of points ``xy`` : (M, 2) [m]; may lie outside the grid."""
        return np.floor((np.asarray(xy, dtype=np.float64) - self.origin[:2])
                        / self.voxel_size).astype(np.int64)


@dataclass(frozen=True)
class Room:
    """Facts about one segmented room.

    Attributes
    ----------
    room_id : int
        Label used in ``Segmentation.labels`` and ``room_map`` (0, 1, ...).
    point_count : int
        Input points labelled with this room.
    area_m2 : float [m2]
        Floor area: number of 2D cells of the room times voxel_size**2.
    centroid : (3,) ndarray [m]
        Mean of the room's points.
    bbox_min, bbox_max : (3,) ndarray [m]
        Axis-aligned bounds of the room's points.
    height_m : float [m]
        Clear height: the median over the room's cells of ceiling minus floor
        (:mod:`.heights`); NaN when neither was seen.
    volume_m3 : float [m3]
        Volume between the room's floor and its ceiling (:mod:`.heights`); NaN as above.
    floor_z : float [m]
        Height of the room's floor: the median over its cells of the floor surface
        (:mod:`.heights`), not moved by a stray point under the floor as ``bbox_min`` is;
        NaN when no floor was seen.
    """

    room_id: int
    point_count: int
    area_m2: float
    centroid: np.ndarray
    bbox_min: np.ndarray
    bbox_max: np.ndarray
    height_m: float = float('nan')
    volume_m3: float = float('nan')
    floor_z: float = float('nan')

    @property
    def floor_height(self) -> float:
        """[m] ``floor_z``, or the room's lowest point (``bbox_min`` z) where no floor was seen."""
        return float(self.floor_z) if np.isfinite(self.floor_z) else float(self.bbox_min[2])

    def to_dict(self) -> dict:
        return {
            'id': int(self.room_id),
            'point_count': int(self.point_count),
            'area_m2': round(float(self.area_m2), 4),
            'centroid': [round(float(v), 4) for v in self.centroid],
            'bbox_min': [round(float(v), 4) for v in self.bbox_min],
            'bbox_max': [round(float(v), 4) for v in self.bbox_max],
            'height_m': round(float(self.height_m), 4),
            'volume_m3': round(float(self.volume_m3), 4),
            'floor_z': round(float(self.floor_z), 4),
        }


@dataclass(frozen=True)
class StageReport:
    """Wall time [s] and peak resident memory [bytes] of one pipeline stage."""

    name: str
    seconds: float
    peak_rss_bytes: int


@dataclass
class Segmentation:
    """Everything the pipeline produced.

    Attributes
    ----------
    labels : (N,) int32
        Room id per input point, in input order; -1 = in no room (outside the interior or a
        non-finite input point).
    grid : VoxelGrid
        The voxel grid of §3.1; 2D maps use its x/y cells.
    pf_map : (nx, ny) float32 [m]
        2D potential-field map: maximum anisotropic PF over each vertical stack (§3.2);
        NaN where the stack has no interior free voxel.
    room_map : (nx, ny) int32
        Room id per 2D cell, -1 outside: the cells of the interior, and the roofed floor next
        to them (``roofed_reach``).
    rooms : list of Room
        One entry per room id, sorted by id.
    dominant_directions : (2, 3) float
        Unit vectors dom1, dom2 used for enclosure (§3.1).
    interior_mask : (nx, ny, nz) bool
        Interior free voxels after the MRF (§3.1).
    busy : (nx, ny, nz) bool
        Busy voxels after vertical morphology.
    potential_field : (nx, ny, nz) float32 [m]
        Anisotropic PF per voxel; NaN outside the interior.
    stages : list of StageReport
        Timings and peak memory, in pipeline order.
    params : SegmentationParams
        Parameters used.
    free_height_map : (nx, ny) float32 ndarray [m] or None
        Per stack, the longest vertical run of voxels holding no point (before the
        morphology) that stands on a voxel with points or a laid floor: where one can walk
        (:mod:`.connections`). None when not computed.
    warnings : list of str
        One line each about the input that the result may suffer from (a cloud that may lie
        on its side, or has nothing facing up: :func:`.directions.up_axis_warning`; rooms so
        high that the cloud may be in feet: :func:`.heights.tall_rooms_warning`).
    """

    labels: np.ndarray
    grid: VoxelGrid
    pf_map: np.ndarray
    room_map: np.ndarray
    rooms: list[Room]
    dominant_directions: np.ndarray
    interior_mask: np.ndarray
    busy: np.ndarray
    potential_field: np.ndarray
    stages: list[StageReport] = field(default_factory=list)
    params: SegmentationParams = field(default_factory=SegmentationParams)
    warnings: list[str] = field(default_factory=list)
    free_height_map: np.ndarray | None = None
    _outlines: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    @property
    def n_rooms(self) -> int:
        return len(self.rooms)

    def room_at(self, xy: np.ndarray, max_distance: float = 0.0) -> np.ndarray:
        """Room id of each query point ``xy`` : (M, 2) [m] (-1 outside the map or any room).

        With ``max_distance`` [m] > 0, a point whose cell is in no room takes the room of the
        nearest room cell within that distance (:meth:`room_map_within`).
        """
        cell_map = self.room_map if max_distance <= 0 else self.room_map_within(max_distance)
        return map_value_at(cell_map, self.grid, xy)

    def room_map_within(self, max_distance: float) -> np.ndarray:
        """``room_map`` with every cell within ``max_distance`` [m] of a room given its room.

        Distances are between cell centres; a cell takes the room of the nearest room cell.
        The room map holds the interior of §3.1 and the roofed floor next to it, which stop a
        voxel short of the walls (the voxels holding the wall are busy) and of furniture up to
        the ceiling; the floor there belongs to the room all the same, so a query just off
        the map's rooms (a robot against a wall) is best answered by the room beside it.
        ``Room.area_m2`` stays that of ``room_map``.

        Returns
        -------
        (nx, ny) int32 ndarray
        """
        from scipy import ndimage

        rooms = self.room_map >= 0
        if max_distance <= 0 or rooms.all() or not rooms.any():
            return self.room_map.copy()
        dist, (ni, nj) = ndimage.distance_transform_edt(~rooms, return_indices=True)
        near = ~rooms & (dist * self.grid.voxel_size <= max_distance + 1e-9)
        out = self.room_map.copy()
        out[near] = self.room_map[ni[near], nj[near]]
        return out

    def room_outlines(self, tolerance: float = 0.0) -> dict[int, list[list[np.ndarray]]]:
        """Each room's outline on ``room_map`` in the plan of the z-up frame [m], traced once.

        Parameters
        ----------
        tolerance : float [m]
            0: the outlines follow the room map's cell edges exactly (their area is
            ``area_m2``). Above 0: each stretch of boundary is simplified within this distance
            of its cell corners, shared by the rooms on both sides
            (:mod:`.outline_simplification`).

        Returns
        -------
        dict of int -> list of list of (K, 2) float64 ndarray [m]
            Room id -> its pieces, each ``[outer ring, hole ring, ...]``:
            :func:`.outlines.label_polygons` (outer rings counter-clockwise, holes clockwise,
            the largest piece first), moved to metres by the grid. A room with no cell on the
            map has no entry.
        """
        from .outlines import label_polygons

        key = float(tolerance)
        if key not in self._outlines:
            origin = np.asarray(self.grid.origin[:2], dtype=np.float64)
            s = self.grid.voxel_size
            self._outlines[key] = {
                room: [[origin + ring * s for ring in rings] for rings in pieces]
                for room, pieces in label_polygons(self.room_map, key / s).items()}
        return self._outlines[key]

    @cached_property
    def connections(self) -> list:
        """Where two rooms of ``room_map`` touch: doorways and open boundaries.

        list of :class:`.connections.Connection` (room pair, width [m], centre in the plan of
        the z-up frame [m]), sorted by room pair (:func:`.connections.room_connections`);
        only cells with ``PASSAGE_MIN_HEIGHT`` of ``free_height_map`` count.
        """
        from .connections import PASSAGE_MIN_HEIGHT, room_connections

        passable = (None if self.free_height_map is None
                    else self.free_height_map >= PASSAGE_MIN_HEIGHT - 1e-6)
        return room_connections(self.room_map, self.grid.origin[:2], self.grid.voxel_size,
                                passable)

    def connection_centre(self, connection) -> np.ndarray:
        """(3,) [m] a connection's centre in the z-up frame, at its rooms' mean floor height."""
        rooms = [self.room_by_id(r) for r in connection.rooms]
        floors = [r.floor_height for r in rooms
                  if r is not None and np.isfinite(r.floor_height)]
        z = float(np.mean(floors)) if floors else float('nan')
        return np.array([connection.centre_xy[0], connection.centre_xy[1], z])

    def room_by_id(self, room_id: int) -> Room | None:
        for room in self.rooms:
            if room.room_id == room_id:
                return room
        return None


def map_value_at(cell_map: np.ndarray, grid: VoxelGrid, xy: np.ndarray) -> np.ndarray:
    """Value of a 2D map on ``grid``'s x/y cells at points ``xy`` : (M, 2) [m]; -1 off the map.

    ``cell_map`` is (nx, ny) or (nx, ny, K) (K maps at once); the result is (M,) or (M, K).
    """
    ij = grid.cell_of_xy(np.atleast_2d(xy))
    nx, ny = cell_map.shape[:2]
    inside = (ij[:, 0] >= 0) & (ij[:, 0] < nx) & (ij[:, 1] >= 0) & (ij[:, 1] < ny)
    out = np.full((len(ij),) + cell_map.shape[2:], -1, dtype=np.int32)
    out[inside] = cell_map[ij[inside, 0], ij[inside, 1]]
    return out


@dataclass
class BuildingSegmentation:
    """Every storey of a cloud, each segmented alone (:func:`.pipeline.segment_storeys`).

    Attributes
    ----------
    storeys : list of Segmentation or None
        Storey k's result (k = 0 is the lowest), as :func:`.pipeline.segment_rooms` gives it
        with ``storey`` = k: its labels cover all N input points (-1 on the other storeys).
        Room ids are unique across the storeys (storey k's ids follow storey k - 1's). None
        for a storey that could not be segmented (its reason is in ``errors``).
    levels : Storeys or None
        The storeys found; None for a single-storey cloud.
    errors : dict of int -> str
        Why storey k gave no result (one line each), for the storeys that are None.
    """

    storeys: list[Segmentation | None]
    levels: Storeys | None = None
    errors: dict[int, str] = field(default_factory=dict)

    @property
    def results(self) -> list[tuple[int, Segmentation]]:
        """(storey index, result) of the storeys that were segmented."""
        return [(k, seg) for k, seg in enumerate(self.storeys) if seg is not None]

    @cached_property
    def labels(self) -> np.ndarray:
        """(N,) int32 room id per input point over all storeys; -1 = in no room."""
        out = None
        for _, seg in self.results:
            out = seg.labels.copy() if out is None else np.where(seg.labels >= 0, seg.labels,
                                                                 out)
        return out

    @property
    def warnings(self) -> list[str]:
        """The storeys' warnings, each line once, with the storey that gave it first."""
        seen: dict[str, int] = {}
        for k, seg in self.results:
            for line in seg.warnings:
                seen.setdefault(line, k)
        if len(self.storeys) == 1:
            return list(seen)
        return [f'storey {k}: {line}' for line, k in seen.items()]

    @property
    def connections(self) -> list:
        """``Segmentation.connections`` of every storey (room ids are unique across them)."""
        return [c for _, seg in self.results for c in seg.connections]

    @property
    def rooms(self) -> list[Room]:
        """The rooms of every storey, by id."""
        return [room for _, seg in self.results for room in seg.rooms]

    @property
    def n_rooms(self) -> int:
        return len(self.rooms)

    def storey_of_room(self, room_id: int) -> int | None:
        """Index of the storey holding room ``room_id`` (None: no such room)."""
        for k, seg in self.results:
            if seg.room_by_id(room_id) is not None:
                return k
        return None

    def storey_of_height(self, z: float) -> int:
        """Index of the storey that height ``z`` [m] (z up) falls in; 0 for one storey.

        The storeys are separated inside their slabs (``levels.splits``), so a point on a
        floor or under a ceiling belongs to the storey it stands in.
        """
        if self.levels is None:
            return 0
        return int(self.levels.index_of(np.array([float(z)]))[0])

    def nearest_result(self, k: int) -> tuple[int, Segmentation]:
        """``(k', result)`` of the segmented storey nearest storey ``k`` (the lower on a tie).

        For the outputs that show one storey (a 2D map): storey ``k`` when it was segmented.
        """
        return min(self.results, key=lambda item: (abs(item[0] - k), item[0]))

    def room_at(self, xyz: np.ndarray, max_distance: float = 0.0) -> np.ndarray:
        """Room id of each query point ``xyz`` : (M, 3) [m], z choosing the storey.

        A point is looked up in the room map of the storey its height falls in (the storeys
        are separated inside their slabs, ``levels.splits``); -1 outside every room, and for
        a storey with no result. ``max_distance`` as in :meth:`Segmentation.room_at`.
        """
        xyz = np.atleast_2d(np.asarray(xyz, dtype=np.float64))
        storey = (np.zeros(len(xyz), dtype=np.intp) if self.levels is None
                  else self.levels.index_of(xyz[:, 2]))
        out = np.full(len(xyz), -1, dtype=np.int32)
        for k, seg in self.results:
            mine = storey == k
            if mine.any():
                out[mine] = seg.room_at(xyz[mine, :2], max_distance)
        return out
