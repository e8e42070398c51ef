# The area of interest: interacting lanes of primary and secondary order, pruned to the horizon, cut into cells.
uint8 OK=0
uint8 EGO_OFF_MAP=1
uint8 NO_ROUTE=2
uint8 ROUTE_INVALID=3
uint8 EGO_OFF_ROUTE=4
uint8 ROUTE_SHORTER_THAN_HORIZON=5
uint8 DEGENERATE_LANE=6
uint8 NO_MAP=7

Header header                     # stamp: time of the ego pose used; frame: the map frame
uint8 status
string status_message
geometry_msgs/Pose ego_pose
int64 ego_lane
float64 ego_s                     # [m]
float64 horizon                   # effective horizon ahead [m]
float64 path_length_ahead         # pruned path ahead of the ego [m]
int64[] path_lanes                # the pruned path, in driving order
float64[] path_s_begin            # station range of each path lane [m]
float64[] path_s_end
AoiLane[] lanes
# How the path enters each path lane (issue 16), one per path_lanes entry (empty from a sender that predates them):
# 0 start (the first piece), 1 follow (entered at its start), 2 / 3 a lane change left / right at path_s_begin (an
# overtaking in the own direction: out and back), 4 into the oncoming lane, 5 on along it against its direction,
# 6 back from it (core::Transition).
uint8[] path_via
bool[] path_behind                # the piece lies entirely behind the ego (the ego lane's predecessors)
