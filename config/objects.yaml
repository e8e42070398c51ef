# LiDAR objects: clustering and tracking (units in names or comments).
fixed_frame: map
base_frame: base_link
tf_timeout: 0.05        # [s]
cell_size: 0.25         # clustering grid [m]
min_height: 0.2         # kept points above the base_link ground plane [m] ...
max_height: 2.5         # ... up to this [m]
max_range: 100.0        # [m]
max_length: 20.0        # longer clusters are static (walls) [m]
max_width: 3.5          # wider clusters are static (buildings) [m]
# The ego's own body (mirrors, roof rack) in base_frame: points with ego_min_x <= x <= ego_max_x and
# |y| <= ego_half_width are dropped before clustering. Defaults: the Renault ZOE (4.08 m x 1.73 m body, mirrors
# beyond) with base_link at its rear axle, with a margin. Set your car's; ego_half_width: 0 keeps everything.
ego_min_x: -0.8         # rear end [m], in [-30, 30]
ego_max_x: 3.5          # front end [m], in [ego_min_x, 30]
ego_half_width: 1.0     # half width [m], in [0, 3]
birth_hits: 3           # hits that confirm a track
max_misses: 5           # misses that delete a confirmed track
moving_speed: 1.0       # moving above this [m/s] ...
stopped_speed: 0.5      # ... stopped again below this [m/s]
max_gate_distance: 5.0  # association gate [m]
# Pedestrians and cyclists (issue 17).
vru_split: true             # re-cluster compact clusters finer: a pedestrian beside a pole or another one
vru_split_max_extent: 2.5   # ... clusters at most this long on either map axis [m], (0, 20]
vru_split_cell: 0.1         # ... on cells of max(this, vru_split_cell_per_m * range) [m], > 0
vru_split_cell_per_m: 0.0075  # [m/m], >= 0 (about two 0.2 deg azimuth steps)
vru_split_min_height: 1.0   # ... parted when two pieces have points spanning this in height (people, poles) [m]
vru_moving_speed: 0.5       # a pedestrian or two-wheeler track is moving above this [m/s] ...
vru_stopped_speed: 0.2      # ... stopped again below this [m/s]
max_pedestrian_speed: 4.0   # a pedestrian-sized track surely faster than this is a two-wheeler seen end-on [m/s]
vru_merge_distance: 0.4     # two pedestrian / two-wheeler tracks are one only when closer than this [m]
max_time_gap: 1.0       # a longer gap between scans resets the tracks [s]
azimuth_sigma_deg: 0.2  # cross-range noise of a track's measured centre per metre of range: the LiDAR's azimuth step [deg], in [0, 5]
# Extents (issue 15): a track's box is the largest seen, and at least its class's prior (the unseen part, grown
# away from the sensor); a truck's or bus's length prior is dropped once its length has been seen end to end.
car_length: 4.5         # prior length of a car [m], in [0.5, 30]
car_width: 1.8          # prior width of a car [m], in [0.5, 5]
truck_length: 10.0      # prior length of a truck or bus [m], in [0.5, 30]
truck_width: 2.5        # prior width of a truck or bus [m], in [0.5, 5]
# A tall (truck-class) track whose width was seen whole and is at most van_max_width, and whose length seen so far is
# at most van_max_length, is a van: van priors instead of the truck's (issue 15: a 5.4 m van is not a 10 m truck).
van_length: 6.0         # prior length of a van [m], in [0.5, 30]
van_width: 2.0          # prior width of a van [m], in [0.5, 5]
van_max_width: 2.3      # widest seen width of a van [m], in [0.5, 5] (vans 1.9-2.1 m, trucks and buses 2.5-2.6 m)
van_max_length: 7.0     # longest seen length of a van [m], in [0.5, 30]
closing_view_angle_deg: 10.0  # a side seen with its far end at least this grazing angle shows the length whole [deg], in [0.1, 45]
# Road users' own motion during the sweep (docs/deskew.md): the points of tracks that move are moved to the stamp
# (p - v t, v from the previous scan's track) before clustering, and published on points_nonground_compensated for
# the free space.
road_user_motion: true
road_user_motion_margin: 0.3  # a point belongs to a moving track inside its box grown by this [m], in [0, 2]
