"""room_segmentation.io."""
