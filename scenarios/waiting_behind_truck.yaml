# Issue 16: a car waiting behind a truck that then drives on. The paper's right turn from the stem; on the eastbound
# lane from the left a 10 m truck waits 25 m before the junction with a car behind it, unseen; the truck drives off
# at 2 s, the car follows at 3 s, both speeding up at 2 m/s^2 to 50 km/h. A stopped road user may start at the
# acceleration bound: the car must never be inside a cell before that cell's earliest_arrival.
name: waiting_behind_truck
description: Right turn; a truck waiting on the eastbound lane hides a car behind it, both drive on
map: builtin:t_intersection
duration: 8.0
seed: 17

ego:
  route: [1004, 1031, 1013]          # right-turn lane -> right-turn connector -> eastbound east
  start_station: 3.0
  speed: {profile: braking, v0: 2.0, deceleration: 0.4, start_time: 2.0}   # creeps up and stops at s = 12 m

actors:
  - id: 1                             # the truck, 25 m before the junction
    type: truck
    lanes: [1011, 1012, 1013]
    start_station: 113.0              # x = -37 m
    speed: {profile: accelerating, v0: 0.0, acceleration: 2.0, start_time: 2.0, v_max: 13.9}
  - id: 2                             # the car waiting behind it, 2 m gap
    type: car
    lanes: [1011, 1012, 1013]
    start_station: 103.75             # x = -46.25 m: its front at -44 m, the truck's rear at -42 m
    speed: {profile: accelerating, v0: 0.0, acceleration: 2.0, start_time: 3.0, v_max: 13.9}
  - id: 3                             # a car approaching behind the queue at 30 km/h, braking to a stop
    type: car
    lanes: [1011, 1012, 1013]
    start_station: 40.0               # x = -110 m
    speed: {profile: braking, v0: 8.33, deceleration: 2.0, start_time: 4.5}
