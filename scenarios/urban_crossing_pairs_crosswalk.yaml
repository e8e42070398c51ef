# Issue 17: people shoulder to shoulder on the zebra crosswalk (builtin:urban_crossing, no shared data), the variant
# of urban_crossing_van_crosswalk without the van. The ego drives east on 4001 from x = -60 and brakes to a stop
# about 30 m before the crosswalk 4041 (x 0..4). A pair walks north from the south ramp 4042 from t = 1 s, 0.5 m
# apart (centres: their shoulders touch); three walk south from the north ramp (-4043, -4041, -4042) from t = 0.5 s,
# 0.5 m apart. Closer than the clusterer's fine split parts (0.3 m gaps): each group is one cluster of the grid.
name: urban_crossing_pairs_crosswalk
description: urban crossing, a pair and a group of three shoulder to shoulder on the crosswalk
map: builtin:urban_crossing
duration: 10.0
seed: 29

ego:
  route: [4001, 4002, 4003, 4004]
  start_station: 40.0
  speed: {profile: braking, v0: 6.0, deceleration: 1.5, start_time: 3.0}   # stops at x = -30 at t = 7 s

actors:
  - {id: 1, type: pedestrian, lanes: [4042, 4041, 4043], start_station: 1.0, start_delay: 1.0, lateral_offset: -0.25,
     speed: {profile: constant, v: 1.3}}
  - {id: 2, type: pedestrian, lanes: [4042, 4041, 4043], start_station: 1.0, start_delay: 1.0, lateral_offset: 0.25,
     speed: {profile: constant, v: 1.3}}
  - {id: 3, type: pedestrian, lanes: [-4043, -4041, -4042], start_station: 1.0, start_delay: 0.5, lateral_offset: -0.5,
     speed: {profile: constant, v: 1.2}}
  - {id: 4, type: pedestrian, lanes: [-4043, -4041, -4042], start_station: 1.0, start_delay: 0.5, lateral_offset: 0.0,
     speed: {profile: constant, v: 1.2}}
  - {id: 5, type: pedestrian, lanes: [-4043, -4041, -4042], start_station: 1.0, start_delay: 0.5, lateral_offset: 0.5,
     speed: {profile: constant, v: 1.2}}

sensor: {model: vlp32c}
