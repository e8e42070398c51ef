# Two-lane counter-clockwise roundabout: the ego enters from the south arm (route straight across to the north exit),
# a car circulates on the outer ring lane and passes the south entry, another waits at the west entry's give-way line.
# Map: builtin:roundabout (ring radius 13-20 m, arms every 90 deg; ids in case_study_maps.hpp).
name: roundabout
description: Ego entering from the south arm, a car circulating on the ring, one waiting at the west entry
map: builtin:roundabout
duration: 8.0
seed: 21

ego:
  route: [3024, 3044, 3008, 3001, 3002, 3052, 3032]   # south entry -> entry connector -> outer ring -> north exit
  start_station: 70.0                                 # y = -60 m, 40 m before the outer kerb
  speed: {profile: braking, v0: 6.0, deceleration: 1.2, start_time: 3.0}   # stops at the entry at t = 8 s

actors:
  - id: 1                             # circulating on the outer ring lane, from the north-west, passes the south
    type: car
    lanes: [3004, 3005, 3006, 3007, 3008, 3001, 3002, 3003]
    start_station: 0.0
    speed: {profile: constant, v: 6.0}
  - id: 2                             # waiting at the west entry's give-way line
    type: car
    lanes: [3023, 3043]
    start_station: 96.0
    speed: {profile: stopped}
  - id: 3                             # a truck leaving by the east exit
    type: truck
    lanes: [3051, 3031]
    start_station: 10.0
    speed: {profile: constant, v: 5.0}
