# Free space for the Renault ZOE's roof VLP-32C (units in names or comments).
fixed_frame: map
tf_timeout: 0.05          # [s]
window_size_x: 200.0      # occupancy grid window around the ego [m]
window_size_y: 200.0
resolution: 0.2           # [m]
azimuth_step_deg: 0.2     # one ray per angular bin [deg]
min_obstacle_height: 0.2  # obstacle points: this far above the local ground ... [m]
max_obstacle_height: 2.5  # ... up to this (branches and bridges above do not block) [m]
sensor_height: 1.85       # fallback ground level below the sensor [m]
min_range: 0.0            # field of view [m]
max_range: 100.0          # VLP-32C range [m]
blind_sectors_deg: []     # [start, end, ...] sensor-frame azimuths the sensor cannot see [deg]
speckle_kernel: 3         # morphological closing of unknown speckles [cells]; 0: off
temporal_fusion: false    # the paper's characterization is instantaneous
fusion_decay_time: 1.0    # [s]
