# Issue 14's "a car parked half off its lane": the ego drives the left lane at 10 m/s towards three parked cars: car
# 1001 half off the road on the right lane's outer edge (its centre on the edge), car 1002 straddling the line
# between the right and the middle lane (half in each), car 1003 on the middle lane 1.4 m left of its centre, its
# left side 0.55 m into the ego's lane. Every lane a car's footprint covers has Occupied cells there (the truth's
# rule: 0.01 m2 of a cell), also where less than a third of the cell is covered.
# Map: builtin:overtaking (lanes 2001.. right, 2011.. middle, 2021.. left; x -100 -> 400, 100 m lanelets).
name: parked_half_off
description: Left lane at 10 m/s past cars parked half off the road, across a lane line and partly in the ego lane
map: builtin:overtaking
duration: 7.0
seed: 43

ego:
  route: [2021, 2022, 2023]
  start_station: 30.0                 # x = -70 m; x = 0 at the end
  speed: {profile: constant, v: 10.0}

static_obstacles:
  - {type: parked_car, id: 1001, lane: 2001, station: 70.0, lateral_offset: -1.75}   # x = -30, half off the road
  - {type: parked_car, id: 1002, lane: 2001, station: 95.0, lateral_offset: 1.75}    # x = -5, across a lane line
  - {type: parked_car, id: 1003, lane: 2012, station: 25.0, lateral_offset: 1.4}     # x = 25, 0.55 m in 2022
