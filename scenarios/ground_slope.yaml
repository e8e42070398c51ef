# Ground-segmentation test scene: the 3-lane road climbing at 6 % towards the east (and falling behind the ego), flat
# ground nowhere. The ego pitches with the road. One car ahead on the right lane, a wall along the left edge.
name: ground_slope
description: 6 % uphill road, ego in the middle lane at 8 m/s, a car ahead, a wall along the road
map: builtin:overtaking
duration: 2.0
seed: 41

ground:
  type: slope
  grade: 0.06                         # +6 cm per metre
  uphill_heading_deg: 0.0             # towards +x (east), the driving direction
  origin: [0.0, 0.0]
  z: 0.0

ego:
  route: [2012, 2013]
  start_station: 0.0
  speed: {profile: constant, v: 8.0}

actors:
  - id: 1
    type: car
    lanes: [2002, 2003]
    start_station: 25.0
    speed: {profile: constant, v: 6.0}

static_obstacles:
  - type: wall
    from: [-50.0, 8.0]
    to: [150.0, 8.0]
    thickness: 0.3
    height: 2.5
