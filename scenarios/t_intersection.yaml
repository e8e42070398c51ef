# The paper's T-intersection (fig. 4): the ego turns right from the stem and gives way to the eastbound lane coming
# from the left. Two cars waiting to turn left stand in the left-turn connector where it crosses the eastbound lane
# and hide it; a third car approaches on the eastbound lane from the far left and brakes before the junction.
# Map: builtin:t_intersection (ids in include/interaction_lane_grid/core/case_study_maps.hpp).
name: t_intersection
description: Right turn at a give-way T-intersection, eastbound lane hidden by two stopped left-turners (paper fig. 4)
map: builtin:t_intersection
duration: 8.0
seed: 4
tf_rate: 50

ego:
  route: [1004, 1031, 1013]          # right-turn lane -> right-turn connector -> eastbound east
  start_station: 3.0                  # 12 m before the give-way line (end of 1004)
  speed: {profile: braking, v0: 2.0, deceleration: 0.4, start_time: 2.0}   # creeps up and stops at s = 12 m

actors:
  - id: 1                             # first left-turner, straddles the south half of the eastbound lane 1012
    type: car
    lanes: [1032, 1023]
    start_station: 7.0
    speed: {profile: stopped}
  - id: 2                             # second, 1 m ahead of it, straddles the north half of 1012 (and 1022)
    type: car
    lanes: [1032, 1023]
    start_station: 12.5
    speed: {profile: stopped}
  - id: 3                             # from the far left on the eastbound lane, brakes behind the blocked junction
    type: car
    lanes: [1011, 1012, 1013]
    start_station: 78.0               # x = -72 m
    speed: {profile: braking, v0: 8.33, deceleration: 2.0, start_time: 4.8}  # queues at x = -14.6 m (t = 9 s)

sensor:
  model: vlp32c
