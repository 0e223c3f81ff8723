# Where two rooms touch on the room map: a doorway, or an open boundary between two rooms.
# One message per stretch of contact: two doors between the same rooms are two connections.

# The two room ids, room_a < room_b.
int32 room_a
int32 room_b

# Length of the stretch of contact [m]: the largest distance between two of its cell edges,
# plus one cell. A doorway reads about its clear width, less up to a cell at each jamb.
float64 width_m

# Centre of the stretch, at the mean lowest point of the two rooms, in the frame of the input.
geometry_msgs/Point centre
