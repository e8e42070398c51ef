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
birth_hits: 3           # hits that confirm a track
max_misses: 5           # misses that delete a confirmed track
moving_speed: 1.0       # moving above this [m/s] ...
stopped_speed: 0.5      # ... stopped again below this [m/s]
max_gate_distance: 5.0  # association gate [m]
max_time_gap: 1.0       # a longer gap between scans resets the tracks [s]
