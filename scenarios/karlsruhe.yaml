# Real map: the Lanelet2 mapping example of Karlsruhe (shared data). The ego drives west on a two-way street into the
# mini roundabout near (258, 1064) and leaves it by the south exit; a car from the north crosses the roundabout and
# leaves east (towards the ego), a car drives east away from the roundabout, a two-wheeler follows the ego.
# Two-way lanelets carry both directions on one centre line: everyone keeps 1.5 m right of it (lateral_offset).
# The map path is relative to this file (repository at /work/main, data at /work/shared/data).
name: karlsruhe
description: Karlsruhe mini roundabout, ego entering from the east, three other road users
map: ../../shared/data/maps/lanelet2_mapping_example_karlsruhe.osm
duration: 12.0
seed: 31

ego:
  route: [-45370, -45368, -45366, -45364, -45362, -45360, -45358, -45356, 45334, 45332, 45336, 45308, 45310, 45316,
          45320]
  start_station: 12.0
  lateral_offset: -1.5
  speed: {profile: constant, v: 6.0}

actors:
  - id: 1                             # from the north through the roundabout, leaves east
    type: car
    lanes: [45300, 45302, 45306, 45308, 45310, 45316, 45322, 45324, 45328, 45356, 45358, 45360, 45362, 45364, 45366]
    start_station: 0.0
    lateral_offset: -1.5
    speed: {profile: constant, v: 4.0}
  - id: 2                             # eastbound, driving away from the roundabout
    type: car
    lanes: [45358, 45360, 45362, 45364, 45366, 45368, 45370]
    start_station: 0.0
    lateral_offset: -1.5
    speed: {profile: constant, v: 5.0}
  - id: 3                             # two-wheeler 10 m behind the ego, same speed
    type: two_wheeler
    lanes: [-45370, -45368, -45366, -45364, -45362, -45360, -45358, -45356, 45334, 45332, 45336, 45308, 45310, 45316,
            45320]
    start_station: 2.0
    lateral_offset: -1.5
    speed: {profile: constant, v: 6.0}
