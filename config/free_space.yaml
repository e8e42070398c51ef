# Free space for the Renault ZOE's roof VLP-32C (units in names or comments).
fixed_frame: map
tf_timeout: 0.05          # [s]
window_size_x: 200.0      # occupancy grid window around the ego [m]
window_size_y: 200.0
resolution: 0.2           # [m]
azimuth_step_deg: 0.2     # one ray per angular bin [deg]
min_obstacle_height: 0.2  # obstacle points: this far above the local ground ... [m]
max_obstacle_height: 2.5  # ... up to this (branches and bridges above do not block) [m]
sensor_height: 1.85       # fallback ground level below the sensor, when a scan has no near ground return [m]
# Field of view from the sensor model (docs/field_of_view.md): the far limit is where the beams still reach the
# ground within max_range, the near limit where the steepest beam still hits a road user of min_road_user_height;
# the sensor's height comes from tf over the local ground estimate.
sensor_model: vlp32c      # beam table: vlp32c | vlp16 | hdl64e
beam_elevations_deg: []   # [deg] a custom beam table instead of sensor_model's (any order)
min_road_user_height: 0.5 # smallest road user the near limit must still see [m], in [0, 10]
min_range: 0.0            # the near limit is at least this [m]
max_range: 100.0          # VLP-32C range [m] (HDL-64E: 120)
blind_sectors_deg: []     # [start, end, ...] sensor-frame azimuths the sensor cannot see [deg]
speckle_kernel: 3         # morphological closing of unknown speckles [cells], never behind an obstacle; 0: off
temporal_fusion: false    # the paper's characterization is instantaneous
fusion_decay_time: 1.0    # [s]
fov_follows_sweep: true   # the field of view along the sweep (deskewed clouds; false when the ground nodelet's deskew is off)
sweep_pose_step: 0.01     # the sweep's poses from tf at most this far apart [s], [0.001, 0.1]
