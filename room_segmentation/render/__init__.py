"""room_segmentation.render."""
