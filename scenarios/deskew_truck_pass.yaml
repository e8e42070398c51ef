# Issue 15, motion compensation: the ego at 20 m/s in the middle lane passes a 10 m truck driving at 8 m/s on the
# right lane. One sweep lasts 0.1 s: uncompensated, the ego's 2 m of travel during it shifts every return by up to
# 2 m depending on when it was fired, smearing the truck's side along the lane and its corners into the cells around
# it. For the deskew on / off comparison (test/unit/deskew_scenario_ros_test.cpp, docs/deskew.md).
# Map: builtin:overtaking (lanes 2001.. right, 2011.. middle, 2021.. left; x -100 -> 400, 100 m lanelets).
name: deskew_truck_pass
description: Middle lane at 20 m/s past a 10 m truck at 8 m/s on the right lane, a car on the left lane behind
map: builtin:overtaking
duration: 5.0
seed: 15

ego:
  route: [2012, 2013, 2014, 2015]
  start_station: 0.0                  # x = 0 m
  speed: {profile: constant, v: 20.0}

actors:
  - id: 1                             # right lane, centre 15 m ahead of the ego: passed within ~3 s
    type: truck
    lanes: [2002, 2003, 2004, 2005]
    start_station: 15.0
    size: {length: 10.0, width: 2.5, height: 3.5}
    speed: {profile: constant, v: 8.0}
  - id: 2                             # left lane, 10 m ahead, slower: passed too
    type: car
    lanes: [2022, 2023, 2024, 2025]
    start_station: 10.0
    speed: {profile: constant, v: 12.0}
