# Ground segmentation for the Renault ZOE's roof VLP-32C (units in names or comments).
base_frame: base_link
use_tf: true              # gravity and mounting from tf (velodyne -> base_link)
tf_timeout: 0.05          # [s]
publish_labelled: false
# Motion compensation, once for every consumer (docs/deskew.md): clouds with a per-point time field (Velodyne `time`
# float32 s, Ouster `t` uint32 ns, Hesai `timestamp` float64 s) are deskewed to their stamp with the sensor's motion
# from tf. Clouds without one are processed as they are (one warning).
deskew: true              # the road users' own motion is compensated by the objects nodelet (docs/deskew.md)
fixed_frame: map          # odom or map: the frame the sensor's motion over the sweep is taken in
deskew_pose_step: 0.01    # tf sampled at most this far apart over the sweep [s], [0.001, 0.1]
deskew_max_time_span: 0.5 # point times spanning more (or further from the stamp): the cloud is rejected [s], [0.01, 2]
deskew_time_step: 0.0002  # points fired within one step share one pose [s], [1e-5, 0.01]
mount: {x: 1.0, y: 0.0, height: 1.85, roll: 0.0, pitch: 0.0, yaw: 0.0}  # used when use_tf is false [m, rad]
min_range: 1.0            # returns closer are invalid (the car itself) [m]
max_range: 120.0          # [m]
sectors: 180              # azimuth sectors of the polar grid (2 deg)
ground_threshold: 0.2     # ground: at most this above the local plane [m]
max_slope: 0.35           # steepest ground [m/m]
pillar_step: 0.3          # a 0.5 deg x 0.25 m pillar rising more than this is a wall / car side [m]
