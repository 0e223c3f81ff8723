# One closed boundary of a room's cells on its storey's room map, in the frame of the input
# cloud [m], at the room's floor height (the lowest of its points); the first point is not
# repeated at the end. The edges follow the map's cells, so the rings enclose exactly the
# room's cells (area_m2 of the Room).
# Seen from above, an outer boundary runs counter-clockwise and the boundary of a hole
# (furniture up to the ceiling, a shaft) clockwise, as in GeoJSON (RFC 7946).
geometry_msgs/Point[] points

# True for the boundary of a hole in the piece whose outer boundary comes before it.
bool hole
