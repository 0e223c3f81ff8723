"""Room outlines as GeoJSON (RFC 7946): one Feature per room, for floor plans and GIS tools.

The coordinates are metres in the plan (x, y) of the z-up frame the rooms were segmented in:
the input frame for a z-up cloud, ``(x, -z)`` of the input for a y-up one (``io.axes``). They
are not longitude and latitude: RFC 7946 (section 4) allows another reference system by prior
arrangement, and ``properties.coordinate_units`` of the collection says which.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..core.result import BuildingSegmentation

DECIMALS = 4
"""Coordinates are rounded to 0.1 mm."""


def room_features(segmentation, tolerance: float = 0.0) -> list[dict]:
    """One GeoJSON Feature per room of a Segmentation or a BuildingSegmentation.

    Parameters
    ----------
    segmentation : Segmentation or BuildingSegmentation
        In the z-up frame.
    tolerance : float [m]
        0: the polygons follow the room map's cell edges exactly. Above 0: each stretch of
        boundary is simplified within this distance, neighbouring rooms sharing their edges
        (``Segmentation.room_outlines``); the polygons' area then differs a little from
        ``area_m2``.

    Returns
    -------
    list of dict
        Each with a Polygon (one region) or MultiPolygon geometry (null for a room with no
        cell on the map, RFC 7946 3.2): the room's cells on its storey's room map, outer
        rings counter-clockwise and holes clockwise, closed (first position repeated last),
        and properties ``room_id``, ``storey``, ``area_m2`` (that of
        the room map, which the exact polygons enclose), ``point_count``, ``floor_z``
        (the median height of the room's floor [m]; null when no floor was seen),
        ``height_m`` (clear height) and ``volume_m3`` (``core.heights``; null when the floor
        or the ceiling was not seen).
    """
    results = (segmentation.results if isinstance(segmentation, BuildingSegmentation)
               else [(0, segmentation)])
    features = []
    for storey, seg in results:
        for room in seg.rooms:
            polygons = [[_closed_positions(ring) for ring in rings]
                        for rings in seg.room_outlines(tolerance).get(int(room.room_id), [])]
            if not polygons:                        # no cell on the room map: no outline
                geometry = None
            elif len(polygons) == 1:
                geometry = {'type': 'Polygon', 'coordinates': polygons[0]}
            else:
                geometry = {'type': 'MultiPolygon', 'coordinates': polygons}
            features.append({
                'type': 'Feature', 'id': int(room.room_id), 'geometry': geometry,
                'properties': {'room_id': int(room.room_id), 'storey': int(storey),
                               'area_m2': round(float(room.area_m2), 4),
                               'point_count': int(room.point_count),
                               'floor_z': _finite(room.floor_z),
                               'height_m': _finite(room.height_m),
                               'volume_m3': _finite(room.volume_m3)}})
    return features


def _finite(value: float) -> float | None:
    """``value`` rounded, or None (JSON null) when it is not finite."""
    return round(float(value), DECIMALS) if np.isfinite(value) else None


def _closed_positions(ring: np.ndarray) -> list[list[float]]:
    """A ring (K, 2) [m] as closed GeoJSON positions (the first repeated last), rounded."""
    return np.round(np.vstack([ring, ring[:1]]), DECIMALS).tolist()


def write_room_outlines(path: str | Path, segmentation, up: str = 'z',
                        tolerance: float = 0.0) -> None:
    """Write the rooms' outlines as a GeoJSON FeatureCollection (see :func:`room_features`).

    Parameters
    ----------
    path : str or Path
    segmentation : Segmentation or BuildingSegmentation
    up : {'z', 'y'}
        The up axis of the input, named in the collection's properties.
    tolerance : float [m]
        See :func:`room_features`; written in the collection's properties.
    """
    frame = 'input x, y' if up == 'z' else 'input x, -z (the input is y-up)'
    collection = {
        'type': 'FeatureCollection',
        'properties': {'coordinate_units': 'm', 'coordinate_frame': frame,
                       'outline_tolerance_m': float(tolerance),
                       'generator': 'room_segmentation'},
        'features': room_features(segmentation, tolerance),
    }
    Path(path).write_text(json.dumps(collection, separators=(',', ':'), allow_nan=False)
                          + '\n')
