# Issue 16: a blocker that drives away during the ego's manoeuvre. The paper's T-intersection: two left-turners in
# the connector over the eastbound lane protect it; the front one drives off at 2.5 s and the rear one at 3.5 s
# while the ego pulls out; an eastbound car that was behind them keeps 30 km/h and reaches the junction once they
# are gone. The protection must not outlast the blockers, and no cell is reached before its earliest_arrival.
name: blocker_drives_away
description: T-intersection right turn; the two left-turners protecting the eastbound lane drive away mid-manoeuvre
map: builtin:t_intersection
duration: 8.0
seed: 18

ego:
  route: [1004, 1031, 1013]
  start_station: 3.0
  speed: {profile: accelerating, v0: 1.0, acceleration: 1.0, start_time: 3.0, v_max: 6.0}  # creeps, then pulls out

actors:
  - id: 1                             # rear left-turner, straddles the south half of 1012
    type: car
    lanes: [1032, 1023]
    start_station: 7.0
    speed: {profile: accelerating, v0: 0.0, acceleration: 2.0, start_time: 3.5, v_max: 8.0}
  - id: 2                             # front left-turner, straddles the north half of 1012
    type: car
    lanes: [1032, 1023]
    start_station: 12.5
    speed: {profile: accelerating, v0: 0.0, acceleration: 2.0, start_time: 2.5, v_max: 8.0}
  - id: 3                             # eastbound, from x = -92 m at 30 km/h, on through the junction
    type: car
    lanes: [1011, 1012, 1013]
    start_station: 58.0
    speed: {profile: constant, v: 8.33}
