# Issue 14's "a road user starting beyond the horizon": the paper's right turn at the T-intersection (the ego
# creeps to the give-way line of the stem's right-turn lane and stops) while a car approaches on the eastbound lane
# from the left at 22 m/s (79 km/h). At t = 0 it is 80 m before the map's start (x = -230 m), 233 m from the
# ego: outside the sensor's range and the AOI (100 m upstream of the merge). It enters the AOI at about t = 5.6 s and
# the field of view (79.5 m) at about t = 6.3 s, and is at the junction at the end. A second car from the east on
# the westbound lane starts 40 m before the map too (it is not on an AOI lane: its cells are no one's).
# Map: builtin:t_intersection (ids in include/interaction_lane_grid/core/case_study_maps.hpp).
name: beyond_horizon
description: Right turn at the T-intersection, a fast car driving in from beyond the sensor's range and the AOI
map: builtin:t_intersection
duration: 10.0
seed: 44

ego:
  route: [1004, 1031, 1013]           # right-turn lane -> right-turn connector -> eastbound east
  start_station: 3.0
  speed: {profile: braking, v0: 2.0, deceleration: 0.4, start_time: 2.0}

actors:
  - id: 1                             # from far west on the eastbound lane, 80 m before the map at t = 0
    type: car
    lanes: [1011, 1012, 1013]
    start_station: -80.0              # x = -230 m
    speed: {profile: constant, v: 22.0}
  - id: 2                             # from far east on the westbound lane
    type: car
    lanes: [1021, 1022, 1023]
    start_station: -40.0              # x = 190 m
    speed: {profile: constant, v: 15.0}
