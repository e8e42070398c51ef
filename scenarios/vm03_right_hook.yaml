# Issue 17: the classic right hook (the shared Autoware vm03 map, right-hand traffic). The ego turns right from the
# northbound lane 2249 into the eastbound exit (2270 -> 2286) at 5 m/s; a cyclist rides straight on along the kerb
# beside it (waypoints on the lane's right edge, on to the cycle lane 2308 north of the junction) at 6.5 m/s from
# 15 m behind, so the ego's turn cuts across the cyclist's path at the junction's south-east corner; a pedestrian
# crosses the exit's crosswalk 2291 northwards that the ego turns over.
# The map path is relative to this file (repository at /work/main, data at /work/shared/data).
name: vm03_right_hook
description: vm03 right turn across a cyclist riding straight on beside the ego, a pedestrian on the exit's crosswalk
map: ../../shared/data/maps/autoware_core_vm03_right_hand_intersection.osm
duration: 10.0
seed: 18

ego:
  route: [2249, 2270, 2286, 2296]
  start_station: 20.0
  speed: {profile: constant, v: 5.0}

actors:
  - {id: 1, type: cyclist, waypoints: [[349.9, 455.0], [349.2, 508.0], [348.6, 530.0], [348.0, 557.8], [347.0, 588.0]],
     speed: {profile: constant, v: 6.5}}
  - {id: 2, type: pedestrian, lanes: [2291], start_station: 1.0, start_delay: 1.0, speed: {profile: constant, v: 1.3}}

sensor: {model: vlp32c}
