# Ground-segmentation test scene: every lane of the 3-lane road is crowned (2.5 % cross slope) and the road is
# bounded by 15 cm kerbs, raised sidewalks beyond them. A car parked on the right sidewalk edge, buildings behind the
# sidewalks, a car ahead on the left lane.
name: ground_camber_kerbs
description: Cambered 3-lane road with 15 cm kerbs, a parked car, building facades, ego at 6 m/s
map: builtin:overtaking
duration: 2.0
seed: 51

ground:
  type: flat
  road_profile:
    cross_slope: 0.025                # [m/m], each lane highest on its centre line
    kerb_height: 0.15                 # [m], step at the lane edge where no other lane continues
    extra_width: 0.0

ego:
  route: [2011, 2012]
  start_station: 80.0                 # x = -20 m
  speed: {profile: constant, v: 6.0}

actors:
  - id: 1
    type: car
    lanes: [2021, 2022]
    start_station: 95.0
    speed: {profile: constant, v: 6.0}

static_obstacles:
  - type: parked_car                  # half on the right kerb, 15 m ahead
    lane: 2001
    station: 95.0
    lateral_offset: -2.2
  - type: polygon                     # building block south of the road
    points: [[-60.0, -9.0], [60.0, -9.0], [60.0, -25.0], [-60.0, -25.0]]
    height: 12.0
  - type: box                         # building north of the road
    position: [0.0, 15.0]
    yaw_deg: 0.0
    size: {length: 80.0, width: 12.0, height: 9.0}
