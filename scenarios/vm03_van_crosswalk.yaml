# Issue 17: a pedestrian stepping onto a crosswalk from behind a parked van (the shared Autoware vm03 map). The ego
# drives north straight through the junction (2249 -> 2265 -> 2244) at 5 m/s; a 5.4 m van stands at the right kerb
# of 2265 just before the north arm's crosswalk 2295 (x 349 -> 332.4 westwards, y ~ 549); a pedestrian comes from
# the east sidewalk behind it (1 m before the crosswalk's start, hidden from the ego by the van) after 2 s and
# crosses westwards in front of the ego.
# The map path is relative to this file (repository at /work/main, data at /work/shared/data).
name: vm03_van_crosswalk
description: vm03 pedestrian from behind a parked van onto the crosswalk in front of the ego
map: ../../shared/data/maps/autoware_core_vm03_right_hand_intersection.osm
duration: 9.0
seed: 19

ego:
  route: [2249, 2265, 2244]
  start_station: 20.0
  speed: {profile: constant, v: 5.0}

actors:
  - {id: 1, type: pedestrian, lanes: [2295], start_station: -1.0, start_delay: 2.0, speed: {profile: constant, v: 1.5}}

static_obstacles:
  - {type: parked_car, id: 1001, position: [349.5, 540.5], yaw_deg: 91.6, size: {length: 5.4, width: 2.0, height: 2.5}}

sensor: {model: vlp32c}
