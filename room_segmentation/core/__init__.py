"""The algorithm of Bobkov et al. (ICME 2017), one module per stage; never imports rclpy."""

from .params import SegmentationParams
from .result import Room, Segmentation, SegmentationError, StageReport, VoxelGrid

__all__ = [
    'Room', 'Segmentation', 'SegmentationError', 'SegmentationParams', 'StageReport',
    'VoxelGrid', 'segment_rooms',
]


def segment_rooms(points, params=None, progress=None):
    """Segment ``points`` : (N, 3) [m] into rooms; see :func:`.pipeline.segment_rooms`."""
    from .pipeline import segment_rooms as _segment_rooms

    return _segment_rooms(points, params=params, progress=progress)
