# One characterized cell (section IV, Table II). States in the paper's precedence, most informative first.
uint8 FREE=0
uint8 OCCUPIED=1
uint8 PROTECTED=2
uint8 SAFETY=3
uint8 HIDDEN=4
uint8 UNKNOWN=5

uint32 index                      # walk order on its lane (as in AoiCell)
uint8 state                       # final state
uint8 base_state                  # FREE, OCCUPIED, HIDDEN or UNKNOWN before the object reasoning
float32 free_fraction             # of the cell's area [0..1]
float32 occupied_fraction
float32 hidden_fraction           # unknown inside the field of view
float32 unknown_fraction          # unknown outside the field of view
float64 s_begin                   # [m]
float64 s_end
float64 distance                  # to the ego along the lanes [m]
int32 occupying_object            # id of the object on the cell, -1 when none
int32 cause_object                # id of the object whose safety / protection made it SAFETY / PROTECTED, -1
float32 earliest_arrival          # earliest time from the stamp a road user could be in the cell [s] (issue 16:
                                  # unseen ones from the hidden space tracked over frames, tracked ones predicted
                                  # along their lanes; the minimum): 0 = may be there already (also
                                  # when not tracked: first frame, tracking off); -1 = none can reach it through
                                  # the tracked lanes
bool provably_empty               # HIDDEN or UNKNOWN now, but no road user can have reached it since it was last
                                  # seen free (the state stays HIDDEN / UNKNOWN: it is not seen Free)
geometry_msgs/Point32[] polygon   # counter-clockwise ring [m]
