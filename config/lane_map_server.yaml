# Lane-map server defaults (units in the names or comments).
centerline_step: 0.5          # centerline resampling step [m]
route_update_rate: 10.0       # intended-path updates [Hz]
lane_change_penalty: 30.0     # routing cost of one lane change [m]
max_heading_error_deg: 60.0   # ego yaw vs lane direction when matching the ego to a lane [deg]
ego_lane_hysteresis: 1.0      # keep the ego's last lane while it is within this of it [m], in [0, 5]
marker_lane_ids: false        # label every lane with its id in the map markers
local_map_radius: 1000.0      # lane_map_local: lanes within this of its centre (+ two rings of relations) [m],
                              # in [50, 1e5]; 0: not published (consumers then need the whole lane_map)
local_map_recentre_margin: 200.0  # re-cut lane_map_local around the ego when an AOI lane comes this close to its
                              # edge [m], in (0, local_map_radius / 2]
aoi:                          # area of interest (section III-B)
  horizon: 100.0              # path length of interest ahead of the ego [m] (the paper's value)
  behind: 20.0                # path kept behind the ego [m]
  horizon_time: 0.0           # > 0: horizon = max(horizon, ego speed * horizon_time) [s]
  lane_change_rear: 50.0      # rear span of lane-change neighbours, for traffic from behind [m]
  interaction_upstream: -1.0  # span upstream of a merge/crossing point [m]; < 0: the horizon
  secondary_upstream: 30.0    # upstream span of secondary-order lanes [m] ("pruned very early")
  include_forbidden_lane_changes: false  # also adjacent lanes a lane change into is not allowed
  lane_change_neighbours_primary: false  # false (the paper, III-A): neighbours the path does not change into are
                              # AOI(2); true: AOI(1) "changing" lanes whenever a change is permitted (before issue 16)
  cell_length: 1.0            # cell length along the centerline [m] (the paper's value)
  cell_growth: 0.0            # > 0: cells grow with distance, step = cell_length * (1 + growth * d / horizon)
  cell_borders: true          # draw cell borders in the AOI markers
  vru: true                   # VRU lanes (crosswalks, walkways, cycle lanes) that conflict with the path are AOI(1)
  pedestrian_speed_mps: 1.4   # walking pedestrian [m/s]; pedestrian lanes use max(pedestrian, jogger)
  jogger_speed_mps: 3.0       # jogger [m/s] (0: walkers only)
  cyclist_speed_mps: 7.0      # cyclist, for bicycle lanes [m/s]
  vru_min_ego_speed_mps: 1.0  # floor of the ego speed in its time to the conflict [m/s], > 0
  vru_max_time_s: 10.0        # cap of the ego's time to the conflict [s]
  vru_min_upstream_m: 3.0     # shortest VRU span upstream of the conflict [m]
  vru_cell_length_m: 1.0      # cell length along a VRU lane (a cell spans a crosswalk's whole width) [m]
