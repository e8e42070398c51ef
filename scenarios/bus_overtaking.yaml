# Issue 14 §3 / issue 15 "Object extents": a 12 m bus on an AOI lane. Straight 3-lane road; the ego in the middle
# lane at 10 m/s overtakes a bus on the left lane that starts 25 m ahead at 6 m/s: the bus is seen from behind, at an
# angle, from the side and finally from the front-side as the ego passes it. A car on the right lane ahead drives at
# the ego's speed (seen from behind only, the whole run).
# Map: builtin:overtaking (lanes 2001.. right, 2011.. middle, 2021.. left; x -100 -> 400, 100 m lanelets).
name: bus_overtaking
description: Middle lane at 10 m/s past a 12 m bus on the left lane at 6 m/s; a car ahead on the right lane at 10 m/s
map: builtin:overtaking
duration: 8.0
seed: 21

ego:
  route: [2012, 2013, 2014, 2015]
  start_station: 0.0                  # x = 0 m
  speed: {profile: constant, v: 10.0}

actors:
  - id: 1                             # a 12 m city bus on the left lane, 25 m ahead, slower than the ego
    type: truck
    lanes: [2022, 2023, 2024, 2025]
    start_station: 25.0
    size: {length: 12.0, width: 2.55, height: 3.2}
    speed: {profile: constant, v: 6.0}
  - id: 2                             # right lane, 15 m ahead, the ego's speed: only its rear is ever seen
    type: car
    lanes: [2002, 2003, 2004, 2005]
    start_station: 15.0
    speed: {profile: constant, v: 10.0}
