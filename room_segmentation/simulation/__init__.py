"""room_segmentation.simulation."""
