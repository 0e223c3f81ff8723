"""room_segmentation.evaluation."""
