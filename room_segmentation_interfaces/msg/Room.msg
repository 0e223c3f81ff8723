# Facts about one segmented room (Bobkov et al., ICME 2017), in the frame of the input cloud.

# Room id as used in rooms/cloud (field room_id) and rooms/room_map; 0, 1, ... (unique across
# the storeys of a multi-storey cloud).
int32 room_id

# Storey of the room: 0 = the lowest storey of the cloud (0 for a single-storey cloud).
uint32 storey

# Floor area: number of 2D map cells of the room times resolution^2 [m^2].
float64 area_m2

# Mean of the room's points [m].
geometry_msgs/Point centroid

# Number of input points labelled with this room.
uint32 point_count

# Axis-aligned bounds of the room's points [m].
geometry_msgs/Point bbox_min
geometry_msgs/Point bbox_max

# Clear height: the median over the room's map cells of its ceiling above its floor [m]; and
# the volume between floor and ceiling [m^3]. NaN when the floor or the ceiling was not seen.
float64 height_m
float64 volume_m3

# Height of the room's floor along the up axis [m] (z, or y for a y-up cloud): the median over
# its map cells of the floor surface, not moved by a stray point under the floor as bbox_min
# is. NaN when no floor was seen.
float64 floor_z

# The room's outline on its storey's room map: for each piece of the room (most rooms have one,
# the largest first), its outer boundary, then the boundaries of its holes.
OutlineRing[] outline
