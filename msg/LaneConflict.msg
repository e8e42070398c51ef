# Overlap of a lane's polygon with another lane (interaction types of the paper, section III-A).
uint8 MERGING=0
uint8 DIVERGING=1
uint8 CROSSING=2

int64 other            # the other lane's id
uint8 type             # MERGING, DIVERGING or CROSSING
float64 area           # overlap area [m^2]
float64 s_begin        # station range of the overlap on this lane [m]
float64 s_end
float64 other_s_begin  # station range of the overlap on the other lane [m]
float64 other_s_end
# Who has the right of way here, from the map's regulatory elements (seen from the lane owning this conflict).
uint8 PRIORITY_UNKNOWN=0     # no element decides
uint8 PRIORITY_THIS_LANE=1   # right_of_way: this lane has the right of way, the other yields
uint8 PRIORITY_OTHER_LANE=2  # right_of_way: this lane yields
uint8 PRIORITY_EQUAL=3       # all_way_stop
uint8 PRIORITY_SIGNALIZED=4  # traffic lights on both lanes decide (they go before signs); the phase is not in the map
uint8 priority
bool signalized              # both lanes are controlled by traffic lights
bool priority_carried        # the priority comes from an approach lane's element carried along its successors
