# The interacting lane grid: every AOI cell Free, Occupied, Protected, Safety, Hidden or Unknown.
uint8 OK=0
uint8 DEGRADED=1                  # produced, but an input is missing or stale (see status_message / missing)
uint8 NO_OUTPUT=2                 # no area of interest or no grid: lanes is empty

Header header                     # stamp: the occupancy grid's stamp; frame: the map frame
uint8 status
string status_message
string[] missing                  # inputs missing or older than the tolerance: area_of_interest, grid, fov, objects, tf
float64 aoi_age                   # grid stamp minus input stamps [s]
float64 fov_age
float64 objects_age
bool aoi_same_scan                # the area of interest is the grid's own scan's (the lane-map server follows scans)
bool objects_same_scan            # the objects are the grid's own scan's; else the nearest in stamp, moved along
                                  # their velocity by objects_age to the grid's stamp
bool fov_same_scan                # the field of view is the grid's own scan's
float64 input_wait                # wall time the grid waited for its scan's objects / field of view [s]
LaneGridLane[] lanes
