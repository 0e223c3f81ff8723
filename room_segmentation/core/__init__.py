"""The algorithm of Bobkov et al. (ICME 2017), one module per stage; never imports rclpy."""

from .params import SegmentationParams
from .result import (
    BuildingSegmentation,
    MultiStoreyError,
    Room,
    Segmentation,
    SegmentationError,
    StageReport,
    VoxelGrid,
)

__all__ = [
    'BuildingSegmentation', 'MultiStoreyError', 'Room', 'Segmentation', 'SegmentationError',
    'SegmentationParams', 'StageReport', 'VoxelGrid', 'carry_room_ids', 'segment_rooms',
    'segment_storeys',
]


def segment_rooms(points, params=None, progress=None):
    """Segment ``points`` : (N, 3) [m] into rooms; see :func:`.pipeline.segment_rooms`."""
    from .pipeline import segment_rooms as _segment_rooms

    return _segment_rooms(points, params=params, progress=progress)


def carry_room_ids(previous, current, min_share=0.5):
    """``current`` renumbered from ``previous``; see :func:`.room_ids.carry_room_ids`."""
    from .room_ids import carry_room_ids as _carry_room_ids

    return _carry_room_ids(previous, current, min_share)


def segment_storeys(points, params=None, progress=None):
    """Segment every storey of ``points`` alone; see :func:`.pipeline.segment_storeys`."""
    from .pipeline import segment_storeys as _segment_storeys

    return _segment_storeys(points, params=params, progress=progress)
