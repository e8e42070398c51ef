# Issue 14's "the ego at 20+ m/s with fast cars behind it on the target lane": on the three-lane road the ego
# (22 m/s, 79 km/h) changes from the middle lane into the left lane behind a slower car (50 m of lane change at the
# end of 2012, t = 4.5 .. 6.8 s), while two faster cars approach on the left lane from behind: car 1 at 27 m/s from
# 50 m behind (its safety area, 27^2 / 12 = 61 m, covers the ego's target cells), car 2 at 30 m/s from 110 m behind,
# beyond the sensor's range at t = 0 (it starts 60 m before the road, see start_station below 0 in README.md).
# Map: builtin:overtaking (lanes 2001.. right, 2011.. middle, 2021.. left; x -100 -> 400, 100 m lanelets).
name: highway_lane_change
description: Ego at 22 m/s changes into the left lane with faster cars approaching on it from behind
map: builtin:overtaking
duration: 8.0
seed: 41

ego:
  route: [2011, 2012, 2022, 2023, 2024]
  start_station: 50.0                 # x = -50 m
  lane_change_length: 50.0            # during 2012's last 50 m (x 50 .. 100)
  speed: {profile: constant, v: 22.0}

actors:
  - id: 1                             # left lane, 50 m behind the ego, 5 m/s faster
    type: car
    lanes: [2021, 2022, 2023, 2024, 2025]
    start_station: 0.0                # x = -100 m
    speed: {profile: constant, v: 27.0}
  - id: 2                             # left lane, 110 m behind, 8 m/s faster: out of range at t = 0
    type: car
    lanes: [2021, 2022, 2023, 2024, 2025]
    start_station: -60.0              # x = -160 m, 60 m before the road's start
    speed: {profile: constant, v: 30.0}
  - id: 3                             # middle lane, 50 m ahead, slower: the reason for the lane change
    type: car
    lanes: [2012, 2013, 2014, 2015]
    start_station: 0.0                # x = 0 m
    speed: {profile: constant, v: 18.0}
