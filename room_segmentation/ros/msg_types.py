"""Message classes of either rclpy or the rosbags library behind one namespace.

The converters in :mod:`.pointcloud2` and :mod:`.conversions` always pass every field by
keyword, which both kinds of message classes accept, and turn numpy arrays into the array type
each expects (``array.array`` for rclpy, which is fast to assign; ``ndarray`` for rosbags).
"""

from __future__ import annotations

import array
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np


@dataclass(frozen=True)
class MsgTypes:
    """The message classes used by the converters, and numpy -> message-array converters."""

    Header: Any
    Time: Any
    PointField: Any
    PointCloud2: Any
    OccupancyGrid: Any
    MapMetaData: Any
    Pose: Any
    Point: Any
    Quaternion: Any
    uint8_array: Callable[[np.ndarray], Any]
    int8_array: Callable[[np.ndarray], Any]


def rclpy_types() -> MsgTypes:
    """Classes of the rclpy message packages (needs the ROS 2 Python message packages)."""
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import Point, Pose, Quaternion
    from nav_msgs.msg import MapMetaData, OccupancyGrid
    from sensor_msgs.msg import PointCloud2, PointField
    from std_msgs.msg import Header

    return MsgTypes(
        Header=Header, Time=Time, PointField=PointField, PointCloud2=PointCloud2,
        OccupancyGrid=OccupancyGrid, MapMetaData=MapMetaData, Pose=Pose, Point=Point,
        Quaternion=Quaternion,
        uint8_array=lambda a: array.array('B', np.ascontiguousarray(a, np.uint8).tobytes()),
        int8_array=lambda a: array.array('b', np.ascontiguousarray(a, np.int8).tobytes()))


def rosbags_types(typestore: Any) -> MsgTypes:
    """Classes of a ``rosbags`` type store (e.g. ``get_typestore(Stores.ROS2_JAZZY)``)."""
    t = typestore.types
    return MsgTypes(
        Header=t['std_msgs/msg/Header'], Time=t['builtin_interfaces/msg/Time'],
        PointField=t['sensor_msgs/msg/PointField'], PointCloud2=t['sensor_msgs/msg/PointCloud2'],
        OccupancyGrid=t['nav_msgs/msg/OccupancyGrid'], MapMetaData=t['nav_msgs/msg/MapMetaData'],
        Pose=t['geometry_msgs/msg/Pose'], Point=t['geometry_msgs/msg/Point'],
        Quaternion=t['geometry_msgs/msg/Quaternion'],
        uint8_array=lambda a: np.ascontiguousarray(a, np.uint8).reshape(-1),
        int8_array=lambda a: np.ascontiguousarray(a, np.int8).reshape(-1))
