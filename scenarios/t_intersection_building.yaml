# Issue 14's "a building with a lane behind it": the paper's T-intersection without the left-turners, and a building
# on the south-west corner (x -60..-8, y -60..-5, 10 m high). From the stem the ego sees the eastbound lane from the
# left (1011) only near the junction; a car approaching on it at 30 km/h is behind the building until the last
# seconds. The truth must call the lane behind the building Hidden (the middle of the building's face hides it, not
# only its corners) and the car unknown while no beam reaches it.
# Map: builtin:t_intersection (ids in include/interaction_lane_grid/core/case_study_maps.hpp).
name: t_intersection_building
description: Right turn at the T-intersection, the lane from the left hidden behind a corner building
map: builtin:t_intersection
duration: 8.0
seed: 14
tf_rate: 50

ego:
  route: [1004, 1031, 1013]          # right-turn lane -> right-turn connector -> eastbound east
  start_station: 3.0
  speed: {profile: braking, v0: 2.0, deceleration: 0.4, start_time: 2.0}

actors:
  - id: 3                             # from the far left on the eastbound lane, behind the building
    type: car
    lanes: [1011, 1012, 1013]
    start_station: 78.0               # x = -72 m
    speed: {profile: braking, v0: 8.33, deceleration: 2.0, start_time: 4.8}

static_obstacles:
  - type: polygon                     # corner building south of the main road, west of the stem
    points: [[-60.0, -5.0], [-8.0, -5.0], [-8.0, -60.0], [-60.0, -60.0]]
    height: 10.0

sensor:
  model: vlp32c
