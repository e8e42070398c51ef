# Issue 17: a pedestrian stepping onto a crosswalk from behind a parked van (builtin:urban_crossing, no shared data).
# The ego drives east on 4001 from x = -60 and brakes to a stop about 30 m before the zebra crosswalk 4041 (x 0..4).
# A 5.4 m van stands in the parking lay-by 4051 just west of the crosswalk (x -7.7..-2.3): it hides the south
# walkway ramp 4042, where person 1 waits (y = -8) and from t = 3 s walks north over the ramp, the cycle lane and
# both street lanes. Person 2 comes the other way from the north ramp (-4043, -4041, -4042) from t = 1 s, in view;
# they pass each other 1 m apart (centres) in the eastbound lane.
name: urban_crossing_van_crosswalk
description: urban crossing, a pedestrian from behind a parked van onto the crosswalk, another crossing southwards
map: builtin:urban_crossing
duration: 10.0
seed: 27

ego:
  route: [4001, 4002, 4003, 4004]
  start_station: 40.0
  speed: {profile: braking, v0: 6.0, deceleration: 1.5, start_time: 3.0}   # stops at x = -30 at t = 7 s

actors:
  - {id: 1, type: pedestrian, lanes: [4042, 4041, 4043], start_station: 1.0, start_delay: 3.0,
     speed: {profile: constant, v: 1.4}}
  - {id: 2, type: pedestrian, lanes: [-4043, -4041, -4042], start_station: 1.0, start_delay: 1.0, lateral_offset: 1.0,
     speed: {profile: constant, v: 1.2}}

static_obstacles:
  - {type: parked_car, id: 1001, position: [-5.0, -6.25], yaw_deg: 0.0, size: {length: 5.4, width: 2.0, height: 2.5}}

sensor: {model: vlp32c}
