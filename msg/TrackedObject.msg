# One road user: a tracked cluster, a simulator's ground truth, or any other detector's output. This message is
# the contract between detectors and the grid characterizer: fill every field you can; pose and dimensions are
# required, velocity may be zero with quality saying how much to trust it.
uint8 CLASS_UNKNOWN=0
uint8 CLASS_CAR=1
uint8 CLASS_TRUCK=2
uint8 CLASS_TWO_WHEELER=3
uint8 CLASS_PEDESTRIAN=4

int32 id                          # stable across frames while the track lives
uint8 classification              # CLASS_*, a guess from size for the LiDAR tracker
geometry_msgs/Pose pose           # footprint centre (z = box bottom) and heading (yaw about z) in header.frame_id
geometry_msgs/Vector3 dimensions  # oriented box: x = length along the heading, y = width, z = height [m]
geometry_msgs/Vector3 velocity    # in header.frame_id [m/s]
float32 speed                     # |velocity| [m/s]
float32 yaw_rate                  # [rad/s]
float32[16] covariance            # row-major 4x4 of (x, y, vx, vy) [m, m/s]; zeros when unknown
float32 quality                   # 0..1, confidence in the track (1 for ground truth)
float32 age                       # time since the track was born [s]
uint32 hits                       # frames with a matched detection
bool moving                       # the road user moves. SET IT: the characterizer reads this flag, not speed, for
                                  # the Safety area (only moving objects have one), the heading it matches to a lane
                                  # (velocity when moving, box either way round when not) and stopped blockers.
                                  # LiDAR tracker: speed 2 sigma above 0 and above its moving_speed, stopped again
                                  # below stopped_speed (hysteresis); ground truth: speed > 0.1 m/s. A detector that
                                  # cannot tell: run the characterizer with moving_source: speed (speed > moving_speed)
# The part of the box the detector vouches for (issue 15): seen in its points, or a size its class surely has; the
# rest of the box is a prior's guess. The characterizer makes unseen cells (Hidden, Unknown) Occupied only under this
# part (plus its seen_margin); Safety, lane matching and Protected use the whole box. An axis with 0 here (or a size
# >= the box's) is unknown: the whole axis counts as seen. Ground truth and detectors that measure the whole box
# leave them 0. The LiDAR tracker: a truck's, van's or bus's length not yet seen end to end is the length seen (a
# truck's or bus's at least 5.5 m, the shortest truck), at the end it saw (the prior beyond it, e.g. of a 10 m truck
# seen from behind, is a guess); every width and a car's length are whole (class floors).
float32 seen_length               # along the heading [m], in [0, dimensions.x]; 0: the whole length
float32 seen_width                # across it [m], in [0, dimensions.y]; 0: the whole width
float32 seen_offset_x             # the seen part's centre from the box centre (pose), along the heading [m]
float32 seen_offset_y             # the same, to the heading's left [m]
