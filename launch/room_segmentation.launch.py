"""Start room_segmentation_node with the shipped parameters.

Usage: ``ros2 launch room_segmentation room_segmentation.launch.py cloud_topic:=/map`` and
optionally ``params_file:=/path/to/my.yaml``.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    """The node, its params file and the remapping of its input topic."""
    default_params = os.path.join(get_package_share_directory('room_segmentation'), 'config',
                                  'room_segmentation.yaml')
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value=default_params,
                              description='ROS 2 params file of room_segmentation_node'),
        DeclareLaunchArgument('cloud_topic', default_value='/map',
                              description='sensor_msgs/PointCloud2 topic to segment'),
        Node(package='room_segmentation', executable='room_segmentation_node',
             name='room_segmentation_node', output='screen',
             parameters=[LaunchConfiguration('params_file')],
             remappings=[('cloud_in', LaunchConfiguration('cloud_topic'))]),
    ])
