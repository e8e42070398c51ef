# The characterized cells of one AOI lane, with what a planner needs at a give-way line.
int64 lane
uint8 order                       # 1 or 2 (AoiLane)
uint8 type                        # AoiLane.KEEPING / CHANGING / MERGING / CROSSING / CHANGING_ONCOMING
float64 interaction_distance      # ego's distance to the interaction point [m]
float64 speed_limit               # used for the worst-case arrival [m/s]
# Summary (AOI(1) lanes; zeros for AOI(2)):
float64 visible_distance          # from the interaction point upstream to the first HIDDEN/UNKNOWN cell [m]
int32 first_occupied_index        # first OCCUPIED cell in walk order, -1 when none
int32 first_occupied_object       # its object id, -1 when none or not an object
float32 first_occupied_speed      # that object's speed [m/s]
float64 first_occupied_distance   # along the lane from the interaction point [m]
float64 worst_case_arrival        # time for a vehicle hidden at the first unseen cell to reach the interaction
                                  # point at the speed limit [s]; -1 when nothing is unseen before the lane's end
float64 free_length               # lengths of the lane's cells by final state [m]
float64 occupied_length
float64 protected_length
float64 safety_length
float64 hidden_length
float64 unknown_length
LaneGridCell[] cells
# Go / no-go at the conflict (issue 16): AOI(1) lanes that give way (merging, crossing, oncoming) and hold their own
# interaction point, when the hidden space is tracked; conflict_evaluated false (and the rest 0) otherwise.
bool conflict_evaluated
float64 conflict_arrival          # earliest time from the stamp any road user (tracked or unseen) outside the ego's
                                  # own stream (not ahead of the ego on its path: lead vehicles) could be in the
                                  # conflict area [s]; -1 = none can ever reach it. go is decided on it.
float64 ego_clear_time            # the ego's time to leave the conflict area behind it (from its speed, at a
                                  # comfortable acceleration up to a top speed: the characterizer's arrival_* params) [s]
float64 decision_margin           # conflict_arrival - ego_clear_time [s]; 0 when conflict_arrival is -1
bool go                           # the conflict stays clear for the whole manoeuvre: decision_margin >= the
                                  # characterizer's arrival_min_margin (or nothing can come)
float64 conflict_arrival_all      # as conflict_arrival, of any road user, the ego's lead vehicles included [s]; -1 never
float64 conflict_s_begin          # the conflict area on this lane: its cells over these stations [m]
float64 conflict_s_end
