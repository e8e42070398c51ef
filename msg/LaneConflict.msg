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
