# Ground segmentation for the Renault ZOE's roof VLP-32C (units in names or comments).
base_frame: base_link
use_tf: true              # gravity and mounting from tf (velodyne -> base_link)
tf_timeout: 0.05          # [s]
publish_labelled: false
mount: {x: 1.0, y: 0.0, height: 1.85, roll: 0.0, pitch: 0.0, yaw: 0.0}  # used when use_tf is false [m, rad]
min_range: 1.0            # returns closer are invalid (the car itself) [m]
max_range: 120.0          # [m]
sectors: 180              # azimuth sectors of the polar grid (2 deg)
ground_threshold: 0.2     # ground: at most this above the local plane [m]
max_slope: 0.35           # steepest ground [m/m]
pillar_step: 0.3          # a 0.5 deg x 0.25 m pillar rising more than this is a wall / car side [m]
