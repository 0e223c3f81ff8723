# Every room of one segmentation; header = frame_id and stamp of the input cloud.
std_msgs/Header header

# Edge length of the voxels and 2D map cells the segmentation used [m].
float64 resolution

# One entry per room, sorted by room_id.
Room[] rooms

# Every stretch where two rooms touch (doorways, open boundaries), sorted by room pair: the room
# graph of the rooms above.
RoomConnection[] connections
