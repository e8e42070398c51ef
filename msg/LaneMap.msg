# The HD map's lanes and lane graph, published latched by the lane-map server.
uint8 OK=0
uint8 PARTIAL=1   # some lanelets were skipped (see issues)
uint8 FAILED=2    # no usable map: lanes is empty, status_message says why

Header header
uint8 status
string status_message
string source               # map file, or builtin:NAME
float64 origin_lat          # origin of the local metric frame [deg] (0 with local_x/local_y maps)
float64 origin_lon
string origin_source
string projection           # latlon or local_xy
int64[] skipped_lanelets
string[] issues             # load report: "ERROR lanelet 12: ..." / "warning way 5: ..."
Lane[] lanes
# One load of the map (the server's wall time at the load [ns]): a local map of the same load_id is the same map,
# cut around another place (a consumer keeps its state); another load_id is a new map.
uint64 load_id
# A local map (lane_map_local, issue 20): the lanes whose bounding box meets the disc of local_radius [m] around
# local_centre (map frame) and two rings of the lanes they refer to (core::extractLocalMap); 0: the whole map.
float64 local_radius
geometry_msgs/Point local_centre
