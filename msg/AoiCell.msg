# One cell of an AOI lane: the lane between two stations, bounded by its real left/right bounds.
uint32 index                      # walk order on its lane: from the interaction point upstream (path: ego forward)
float64 s_begin                   # station range on the lane [m]
float64 s_end
float64 distance                  # to the ego along the lanes [m] (path cells: ahead distance, negative behind)
geometry_msgs/Point center        # centerline point at the middle station [m]
geometry_msgs/Point32[] polygon   # counter-clockwise ring, not closed [m]
