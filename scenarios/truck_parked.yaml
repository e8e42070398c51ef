# Issue 14 §3 / issue 15 "Object extents": a 9 m truck stopped on an AOI lane. Straight 3-lane road; the ego in the
# middle lane at 8 m/s passes a truck standing on the right lane (seen from behind, at an angle, from the side, then
# from the front-side). It must stay a stopped truck of its true length (no false speed, so no Safety area), and the
# lane ahead of it, in its shadow, Hidden. A car on the left lane behind the ego overtakes at 12 m/s.
# Map: builtin:overtaking (lanes 2001.. right, 2011.. middle, 2021.. left; x -100 -> 400, 100 m lanelets).
name: truck_parked
description: Middle lane at 8 m/s past a 9 m truck stopped on the right lane; a car overtakes on the left lane
map: builtin:overtaking
duration: 7.0
seed: 22

ego:
  route: [2012, 2013, 2014, 2015]
  start_station: 0.0                  # x = 0 m
  speed: {profile: constant, v: 8.0}

actors:
  - id: 1                             # a 9 m truck stopped on the right lane, its centre 35 m ahead of the ego
    type: truck
    lanes: [2002, 2003, 2004, 2005]
    start_station: 35.0
    size: {length: 9.0, width: 2.5, height: 3.5}
    speed: {profile: stopped}
  - id: 2                             # left lane, 10 m behind the ego, overtaking
    type: car
    lanes: [2021, 2022, 2023, 2024, 2025]
    start_station: 90.0                 # x = -10 m
    speed: {profile: constant, v: 12.0}
