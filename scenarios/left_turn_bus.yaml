# Issue 14's "a left turn across oncoming traffic with a waiting bus hiding an oncoming car", on the paper's
# T-intersection: the ego comes from the east on the westbound lane 1021 and turns left into the stem (1034 ->
# 1006), across the eastbound lanes 1011/1012. A 12 m bus waits in the stem's left-turn connector 1032 (the T has
# no left-turn lane for the eastbound traffic: the connector is the waiting place that stands between the ego and
# the oncoming lane), stopped with its front in the junction. Car 1, oncoming on 1011 at 40 km/h, is behind the
# bus as seen from the ego for most of the run: the truth calls its cells Hidden (not Occupied: no beam reaches
# it), the stack must not call them Free. Car 2 follows it from beyond the AOI (150 m from the junction).
# Map: builtin:t_intersection (ids in include/interaction_lane_grid/core/case_study_maps.hpp).
name: left_turn_bus
description: Left turn across the eastbound lane, a waiting 12 m bus hides an oncoming car
map: builtin:t_intersection
duration: 8.0
seed: 42

ego:
  route: [1021, 1034, 1006]           # westbound east -> left turn into the stem -> stem exit
  start_station: 100.0                # x = 50 m
  speed: {profile: braking, v0: 7.0, deceleration: 1.2, start_time: 1.5}   # stops at x = 19 m, before 1034

actors:
  - id: 1                             # oncoming (eastbound) car, hidden behind the bus
    type: car
    lanes: [1011, 1012, 1013]
    start_station: 40.0               # x = -110 m
    speed: {profile: constant, v: 11.0}
  - id: 2                             # oncoming car from beyond the AOI
    type: car
    lanes: [1011, 1012, 1013]
    start_station: 0.0                # x = -150 m
    speed: {profile: constant, v: 14.0}
  - id: 3                             # 12 m bus waiting in the stem's left-turn connector
    type: truck
    lanes: [1032]
    start_station: 6.5
    size: {length: 12.0, width: 2.55, height: 3.2}
    speed: {profile: stopped}
