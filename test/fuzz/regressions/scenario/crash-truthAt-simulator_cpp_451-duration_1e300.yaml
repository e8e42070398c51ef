# Pending: duration 1e300 s (no upper bound), Simulator::truthAt casts t * rotation_rate to uint32.
# Paper fig. 5a: straight 3-lane road, the ego in the middle lane overtakes a car STOPPED on the right lane; a car on
# the left lane ahead drives at the ego's speed. The stopped car gives no safety area: the space ahead of it is hidden.
# Map: builtin:overtaking (lanes 2001.. right, 2011.. middle, 2021.. left; x -100 -> 400, 100 m lanelets).
name: overtaking_stopped
description: Middle lane at 8 m/s past a stopped car on the right lane, a car on the left lane ahead at 8 m/s
map: builtin:overtaking
duration: 1e300
seed: 11

ego:
  route: [2012, 2013, 2014, 2015]
  start_station: 0.0                  # x = 0 m
  speed: {profile: constant, v: 8.0}

actors:
  - id: 1                             # right lane, 20 m ahead of the ego, stopped
    type: car
    lanes: [2002, 2003, 2004, 2005]
    start_station: 20.0
    speed: {profile: stopped}
  - id: 2                             # left lane, 12 m ahead, same speed as the ego
    type: car
    lanes: [2022, 2023, 2024, 2025]
    start_station: 12.0
    speed: {profile: constant, v: 8.0}
