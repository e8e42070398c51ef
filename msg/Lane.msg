# One lane: a Lanelet2 lanelet in one driving direction. id = lanelet id, or -lanelet id for a two-way
# lanelet driven against its bounds' direction. Geometry in the LaneMap header's frame [m].
int64 id
int64 lanelet_id
string subtype              # road, highway, crosswalk, bicycle_lane, ...
string location             # urban, nonurban or empty
bool vehicle                # vehicles drive it (part of the lane graph)
float64 length              # centerline length [m]
float64 speed_limit         # [m/s]; 0 when unknown (lanes made in code)
geometry_msgs/Point[] left_bound   # in driving direction, z = map elevation [m]
geometry_msgs/Point[] right_bound
geometry_msgs/Point[] centerline   # resampled every centerline_step metres along the paired bounds
float64 centerline_step     # [m] in (0, 10]; a consumer rebuilds the centerline from the bounds at this step
float32[] width             # lane width at each centerline point [m]
int64[] successors
int64[] predecessors
int64 left_neighbour        # same-direction neighbour sharing the left bound; 0 = none
bool lane_change_left       # a lane change into left_neighbour is allowed
int64 right_neighbour
bool lane_change_right
LaneConflict[] conflicts
string speed_limit_source   # "regulatory_element ID", "lanelet tag speed_limit", "default for urban road", ...
int64 oncoming_left         # opposite-direction lane beyond the left bound (shares that way); 0 = none
bool lane_change_oncoming_left  # the left bound lets this lane cross into oncoming_left (overtaking)
int64 reverse_lane          # the same two-way lanelet driven the other way (-id); 0 = none
uint8 PARTICIPANT_VEHICLE=1
uint8 PARTICIPANT_PEDESTRIAN=2
uint8 PARTICIPANT_BICYCLE=4
uint8 participants          # bit mask of PARTICIPANT_*: the road users whose graph the lane is in. Vehicle lanes:
                            # VEHICLE. VRU lanes (vehicle false: crosswalk, walkway, bicycle_lane, participant:* tags):
                            # PEDESTRIAN and/or BICYCLE, as Lanelet2's rules allow them in this direction; their
                            # successors are VRU lanes sharing a bit, their conflicts are with vehicle lanes. 0: nobody
