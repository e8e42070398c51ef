# Fuzz seed (hand-written): every static obstacle type and placement, a lane change, braking and a pedestrian, on a
# built-in map so that the fuzz target goes on to validateScenario and the Simulator.
name: fuzz_seed
map: builtin:overtaking
duration: 3.0
seed: 7
tf_rate: 100
start_stamp: 1700000000.5
ego:
  route: [2012, 2022, 2023]
  start_station: 10.0
  lateral_offset: 0.3
  lane_change_length: 25.0
  speed: {profile: braking, v0: 12.0, deceleration: 4.0, start_time: 1.0}
actors:
  - {id: 1, type: truck, lanes: [2002, 2003], start_station: 30.0, speed: {profile: constant, v: 9.0}}
  - {id: 2, type: pedestrian, lanes: [2011, 2012], start_station: 95.0, lateral_offset: 1.5, speed: {profile: stopped}}
  - id: 3
    type: two_wheeler
    lanes: [2021, 2022]
    start_station: 50.0
    size: {length: 2.2, height: 1.7}
    speed: {profile: constant, v: 6.0}
static_obstacles:
  - {type: parked_car, lane: 2001, station: 60.0, lateral_offset: -2.2, yaw_deg: 5}
  - {type: parked_car, position: [40, -9], yaw_deg: 90}
  - {type: box, position: [20, 15], size: {length: 10, width: 6, height: 8}, z_bottom: -0.5}
  - {type: wall, from: [-50, 8], to: [150, 8], height: 2.5, thickness: 0.5}
  - {id: 50, type: polygon, points: [[0, -12], [10, -12], [5, -20]], height: 3}
ground: {type: slope, z: 0.2, grade: 0.04, uphill_heading_deg: 30, origin: [5, 5]}
sensor: {model: vlp16}
