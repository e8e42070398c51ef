# A lane of the area of interest (tactical level, section III-B, Table I).
uint8 KEEPING=0
uint8 CHANGING=1
uint8 MERGING=2
uint8 CROSSING=3
uint8 CHANGING_ONCOMING=4         # lane change against traffic: an oncoming lane the path borrows (overtaking);
                                  # walked from the interaction point upstream (head-on traffic), priority OTHER_LANE

int64 lane
uint8 order                       # 1: AOI(1), interacts with the path; 2: AOI(2), interacts with AOI(1)
uint8 type                        # KEEPING, CHANGING, MERGING, CROSSING or CHANGING_ONCOMING
int64[] interacts_with            # path lanes (order 1) or AOI(1) lanes (order 2) it interacts with
int64 leads_into                  # for an upstream predecessor: the lane it leads into (0 otherwise)
int64 interaction_other           # the lane of the interaction point on the other side
float64 interaction_s             # interaction point: station on this lane [m]
float64 interaction_other_s       # ... and on interaction_other [m]
float64 interaction_distance      # ego's distance to the interaction point along the path [m]
uint8 priority                    # right of way at a merging/crossing interaction, LaneConflict.PRIORITY_*, seen
                                  # from interaction_other (order 1: the ego's path): THIS_LANE = the path has it
bool signalized                   # both are controlled by traffic lights (the signal decides)
float64 s_begin                   # pruned station range [m]
float64 s_end
AoiCell[] cells
uint8 PARTICIPANT_VEHICLE=1       # (the bits of Lane.participants)
uint8 PARTICIPANT_PEDESTRIAN=2
uint8 PARTICIPANT_BICYCLE=4
uint8 participants                # road users the lane is for: VEHICLE, or PEDESTRIAN / BICYCLE bits of a VRU lane
                                  # (crosswalk, walkway, cycle lane; horizon and cell length of their own)
