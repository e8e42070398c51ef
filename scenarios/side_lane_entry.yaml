# Issue 16: a car entering from a side lane between a blocker and the ego. The paper's T-intersection with its two
# stopped left-turners over the eastbound lane; a westbound car turns left into the stem (1034) and crosses the
# eastbound lane between the blockers and the ego's merge: the protected stretch must stop where that lane joins,
# and its arrival must come from that side lane, not from behind the blockers.
name: side_lane_entry
description: T-intersection right turn; a westbound car turns left into the stem between the blockers and the ego
map: builtin:t_intersection
duration: 8.0
seed: 19

ego:
  route: [1004, 1031, 1013]
  start_station: 3.0
  speed: {profile: braking, v0: 2.0, deceleration: 0.4, start_time: 2.0}

actors:
  - id: 1
    type: car
    lanes: [1032, 1023]
    start_station: 7.0
    speed: {profile: stopped}
  - id: 2
    type: car
    lanes: [1032, 1023]
    start_station: 12.5
    speed: {profile: stopped}
  - id: 3                             # westbound from x = 90 m at 30 km/h, turns left into the stem
    type: car
    lanes: [1021, 1034, 1006]
    start_station: 60.0
    speed: {profile: braking, v0: 8.33, deceleration: 1.0, start_time: 6.0}
  - id: 4                             # eastbound behind the blockers, queues
    type: car
    lanes: [1011, 1012, 1013]
    start_station: 78.0
    speed: {profile: braking, v0: 8.33, deceleration: 2.0, start_time: 4.8}
