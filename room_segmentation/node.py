"""``python -m room_segmentation.node``: the ROS 2 node (see :mod:`room_segmentation.ros.node`)."""

from room_segmentation.ros.node import main

if __name__ == '__main__':
    raise SystemExit(main())
