# The ego vehicle's intended path on the lane graph (strategic level, section III-A).
uint8 OK=0
uint8 NO_MAP=1
uint8 NO_GOAL=2
uint8 NO_EGO_POSE=3    # no transform map -> base_link yet
uint8 EGO_OFF_MAP=4    # the ego is on no vehicle lane (or heading against it)
uint8 NO_ROUTE=5       # the goal cannot be reached from the ego's lane

uint8 START=0
uint8 FOLLOW=1
uint8 CHANGE_LEFT=2
uint8 CHANGE_RIGHT=3
uint8 CHANGE_ONCOMING=4       # lane change against traffic into the oncoming lane (overtaking), driven backwards
uint8 FOLLOW_ONCOMING=5       # still against traffic: the oncoming lane's predecessor
uint8 RETURN_FROM_ONCOMING=6  # back into the own-direction lane beside it

Header header          # stamp: time of the ego pose used; frame: map frame
uint8 status
string status_message
int64 goal_lane
int64[] lanes          # lane ids from the ego's lane to the goal lane
uint8[] transitions    # how each lane is entered (START, FOLLOW, CHANGE_LEFT, CHANGE_RIGHT, *_ONCOMING)
float64 length         # driven length from the ego to the goal lane's end [m]
int32 lane_changes
float64 ego_s          # ego station on lanes[0] [m]
geometry_msgs/Pose ego_pose
