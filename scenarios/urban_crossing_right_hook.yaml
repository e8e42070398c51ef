# Issue 17: the classic right hook (builtin:urban_crossing, no shared data). The ego drives east at 5.5 m/s from
# x = -4 and turns right into the side street (4002 -> 4021 -> 4022) at x = 36, across the one-way cycle lane
# 4031 -> 4034 beside it. Cyclist 1 rides that cycle lane at 4 m/s from 6 m ahead of the ego: the ego overtakes it
# and turns across its path with the cyclist 5 m behind (it reaches the side street's mouth 1.2 s after the ego).
# Cyclist 2 comes from 26 m behind at 6 m/s.
name: urban_crossing_right_hook
description: urban crossing, right turn across the cycle lane with a cyclist beside and one behind the ego
map: builtin:urban_crossing
duration: 10.0
seed: 28

ego:
  route: [4001, 4002, 4021, 4022]
  start_station: 96.0
  speed: {profile: constant, v: 5.5}

actors:
  - {id: 1, type: cyclist, lanes: [4031, 4032, 4033, 4034], start_station: 101.9, speed: {profile: constant, v: 4.0}}
  - {id: 2, type: cyclist, lanes: [4031, 4032, 4033, 4034], start_station: 70.0, speed: {profile: constant, v: 6.0}}

sensor: {model: vlp32c}
