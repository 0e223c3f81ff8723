"""room_segmentation.ros."""
