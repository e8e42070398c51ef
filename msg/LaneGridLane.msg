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
