# Issue 17: a group crossing at a signalised intersection (the shared Autoware vm03 map, right-hand traffic). The
# ego drives north on the rightmost lane 2249 and stops 29 m before the crosswalk 2292 that spans the south arm
# (y ~ 515, x 319.6 -> 350.5): its light is red. Four people step off the east kerb and cross westwards in front of
# it (2292 walked in reverse: station 0 is the east kerb), two come the other way from the middle of the road, one
# waits at the kerb of the east arm's crosswalk 2291 and then crosses it northwards, one walks north on the east
# sidewalk (waypoints), and a cyclist rides east on the cycle lane 2305 across the ego's path.
# The map path is relative to this file (repository at /work/main, data at /work/shared/data).
name: vm03_crosswalk_group
description: vm03 signalised intersection, a group of pedestrians crossing in front of the stopped ego, a cyclist
map: ../../shared/data/maps/autoware_core_vm03_right_hand_intersection.osm
duration: 10.0
seed: 17

ego:
  route: [2249, 2265, 2244, 2301]
  start_station: 15.0
  speed: {profile: braking, v0: 6.0, deceleration: 1.2, start_time: 1.0}   # stops at station 36 at t = 6 s

actors:
  - {id: 1, type: pedestrian, lanes: [2292], reverse: true, start_station: 0.5, lateral_offset: 0.8,
     speed: {profile: constant, v: 1.4}}
  - {id: 2, type: pedestrian, lanes: [2292], reverse: true, start_station: 0.2, lateral_offset: -0.4,
     start_delay: 0.5, speed: {profile: constant, v: 1.3}}
  - {id: 3, type: pedestrian, lanes: [2292], reverse: true, start_station: 0.0, lateral_offset: 0.3,
     start_delay: 1.5, speed: {profile: constant, v: 1.2}}
  - {id: 4, type: pedestrian, lanes: [2292], reverse: true, start_station: 0.0, lateral_offset: -1.1,
     start_delay: 2.5, speed: {profile: constant, v: 1.6}}
  - {id: 5, type: pedestrian, lanes: [2292], start_station: 18.0, lateral_offset: 0.5,
     speed: {profile: constant, v: 1.3}}
  - {id: 6, type: pedestrian, lanes: [2292], start_station: 16.5, lateral_offset: -0.6,
     speed: {profile: constant, v: 1.1}}
  - {id: 7, type: pedestrian, lanes: [2291], start_station: 0.0, stops: [{station: 0.4, wait: 3.0}],
     speed: {profile: constant, v: 1.4}}
  - {id: 8, type: pedestrian, waypoints: [[351.2, 492.0], [351.0, 511.5]], speed: {profile: constant, v: 1.5}}
  - {id: 9, type: cyclist, lanes: [2305], start_station: 12.0, speed: {profile: constant, v: 5.0}}

sensor: {model: vlp32c}
