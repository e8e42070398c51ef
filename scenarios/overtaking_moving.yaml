# Paper fig. 5b: the same road as overtaking_stopped.yaml, but the right-lane car drives at 10 m/s: the space ahead
# of it is its safety area (d = v^2 / 12 m at a = -6 m/s^2). The car on the left lane ahead drives at the ego's speed.
# Map: builtin:overtaking (lanes 2001.. right, 2011.. middle, 2021.. left; x -100 -> 400, 100 m lanelets).
name: overtaking_moving
description: Middle lane at 8 m/s, a car at 10 m/s on the right lane, a car on the left lane ahead at 8 m/s
map: builtin:overtaking
duration: 6.0
seed: 12

ego:
  route: [2012, 2013, 2014, 2015]
  start_station: 0.0                  # x = 0 m
  speed: {profile: constant, v: 8.0}

actors:
  - id: 1                             # right lane, 20 m ahead of the ego, pulling away at 10 m/s
    type: car
    lanes: [2002, 2003, 2004, 2005]
    start_station: 20.0
    speed: {profile: constant, v: 10.0}
  - id: 2                             # left lane, 12 m ahead, same speed as the ego
    type: car
    lanes: [2022, 2023, 2024, 2025]
    start_station: 12.0
    speed: {profile: constant, v: 8.0}
