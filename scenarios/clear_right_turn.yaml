# Issue 16: a go / no-go that can say go. The paper's right turn at the T-intersection with good visibility and no
# one near: the ego comes up the stem from 55 m before the junction at 6 m/s and turns right onto the eastbound lane
# without stopping; an eastbound car comes from the west at 60 km/h, out of the sensor's range until about 13 s,
# and reaches the merge at about 18 s, about 4 s after the ego has merged. Go is right near the junction (the merge
# stays clear for the whole manoeuvre); the soundness test checks that no true road user is in a go's conflict area
# before its conflict_arrival, and the car does enter it later.
name: clear_right_turn
description: T-intersection right turn without stopping, clear junction, a car far back on the eastbound lane
map: builtin:t_intersection
duration: 18.5
seed: 61

ego:
  route: [1001, 1002, 1004, 1031, 1013]
  start_station: 40.0                 # y = -80 m, 55 m before the junction's give-way line
  speed: {profile: constant, v: 6.0}

actors:
  - id: 1                             # eastbound from x = -300 m (out of the sensor's range) at 60 km/h
    type: car
    lanes: [1011, 1012, 1013]
    start_station: -150.0
    speed: {profile: constant, v: 16.7}
