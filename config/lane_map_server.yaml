# Lane-map server defaults (units in the names or comments).
centerline_step: 0.5          # centerline resampling step [m]
route_update_rate: 10.0       # intended-path updates [Hz]
lane_change_penalty: 30.0     # routing cost of one lane change [m]
max_heading_error_deg: 60.0   # ego yaw vs lane direction when matching the ego to a lane [deg]
marker_lane_ids: false        # label every lane with its id in the map markers
