# Issue 16: a car emerging from behind stopped cars. The ego comes from the east and waits to turn left into the
# stem; two cars stopped in the stem's left-turn lane and connector hide the eastbound lane; an oncoming car drives
# out from behind them at 40 km/h. No cell may be promised empty, nor reached later than its earliest_arrival.
# Map: builtin:t_intersection (ids in include/interaction_lane_grid/core/case_study/case_study_maps.hpp).
name: emerging_behind_stopped
description: Left turn, two stopped cars in the stem's left-turn lane hide an oncoming car that emerges at 40 km/h
map: builtin:t_intersection
duration: 8.0
seed: 16

ego:
  route: [1021, 1034, 1006]           # westbound east -> left turn into the stem -> stem exit
  start_station: 100.0                # x = 50 m
  speed: {profile: braking, v0: 7.0, deceleration: 1.2, start_time: 1.5}   # stops at x = 19 m, before 1034

actors:
  - id: 1                             # first waiting car, in the left-turn connector over the eastbound lane
    type: car
    lanes: [1032, 1023]
    start_station: 5.0
    speed: {profile: stopped}
  - id: 2                             # second, behind it in the left-turn lane
    type: car
    lanes: [1005, 1032, 1023]
    start_station: 9.0
    speed: {profile: stopped}
  - id: 3                             # oncoming (eastbound), emerges from behind the two
    type: car
    lanes: [1011, 1012, 1013]
    start_station: 60.0               # x = -90 m
    speed: {profile: constant, v: 11.1}
