# Grid characterizer (section IV; units in names or comments).
input_tolerance: 0.25         # AOI / field of view / objects older than this vs the grid's stamp are missing [s]
max_input_wait: 0.15          # a grid waits this long (wall time) for its own scan's objects / field of view [s]
wait_for_same_scan: true      # false for a detector at its own rate: no wait, nearest objects predicted
require_objects: false        # without objects: characterize anyway, status DEGRADED
grid_timeout: 0.3             # no grid for this long: publish status NO_OUTPUT, missing occupancy_grid [s]; 0: off
occupied_threshold: 65        # grid values >= this are occupied evidence
free_threshold: 25            # grid values in [0, this] are free evidence
occupied_min_grid_cells: 0.25 # a tracked footprint makes an unseen cell Occupied from this many grid cells' area
occupied_min_area: 0.04      # Occupied from the grid's evidence: this much occupied area in the cell [m^2], 0..2;
                              # less (but some) keeps the cell from being Free (Hidden / Unknown)
free_fraction: 0.9            # Free when this share of the cell is free
deceleration: -6.0            # safety distance d = V^2 / (2 |a|) [m/s^2] (the paper's value)
moving_source: flag           # what makes an object moving: flag (TrackedObject.moving, the tracker's 2-sigma
                              # test with hysteresis) or speed (speed > moving_speed, for detectors without the flag)
moving_speed: 0.5             # with moving_source: speed only: objects faster than this are moving [m/s]
pedestrian_deceleration: -1.5   # a pedestrian's own safety distance V^2 / (2 |a|) [m/s^2] (issue 17), < 0
pedestrian_moving_speed: 0.3    # with moving_source: speed: a pedestrian faster than this is moving [m/s]
two_wheeler_deceleration: -6.0  # a two-wheeler's own safety distance [m/s^2], < 0 (motorcycles; bicycles: about -3)
two_wheeler_moving_speed: 0.5   # with moving_source: speed: a two-wheeler faster than this is moving [m/s]
pedestrian_max_speed: 3.0       # a "pedestrian" faster than this [m/s] gets the two-wheeler's Safety numbers, > 0
lane_match_margin: 0.5        # object centre may be this far outside its lane [m]
lane_match_heading: 0.6       # max heading difference to be on a lane [rad]
protect_with_primary_stopped: false  # stopped objects on AOI(1) lanes also protect upstream
blocker_min_stationary: 1.0   # a blocker must have stood still (moving flag off) this long [s], 0..60
min_passing_width: 1.0        # a gap this wide beside a blocker lets a road user (a two-wheeler) pass [m], 0.1..5
blocker_min_overlap_area: 0.5 # a blocker covers this much of the protected lane's cells [m^2], 0.01..20
occupied_from_objects: true  # hidden/unknown cells under a tracked road user's footprint are occupied
seen_margin: 0.5              # ... under the part of it its detector has seen (TrackedObject.seen_*), grown by this [m], 0..2
default_speed_limit: 13.9     # worst-case arrival speed when a lane has no limit [m/s]
# Hidden space tracked over frames (issue 16): LaneGridCell.earliest_arrival and provably_empty.
track_hidden_space: true      # off: earliest_arrival 0 and provably_empty false everywhere
hidden_speed_factor: 1.6      # an unseen road user drives at most the lane's limit times this, 1..3 (80 in a 50 km/h street)
hidden_pedestrian_speed: 3.0  # [m/s] unseen pedestrians on walkways and crosswalks (a jogger; not the street's limit), (0, 15]
hidden_cyclist_speed: 7.0     # [m/s] unseen cyclists on cycle lanes, (0, 25]
hidden_bin_length: 0.5        # station resolution of the hidden-space set [m], 0.05..5
hidden_max_frame_gap: 1.0     # a longer gap between grids (or time going back) restarts it [s], 0.01..60
hidden_max_ego_jump: 15.0     # the ego moving farther between grids (a relocalization) restarts it [m], 0.1..1000
hidden_scan_duration: 0.1     # a scan's observations span this long after its stamp [s], 0..1
hidden_free_margin: 1.5       # a stretch seen free loses this at both ends (sweep motion, raster) [m], 0..10
hidden_probe_length: 150.0    # stations without a cell (past the AOI cut, lanes overlapping it) probed so far [m], 0..500
# Tracked road users' earliest arrival (min with the hidden space's) and go / no-go per conflict (issue 16).
arrival_max_acceleration: 3.0      # a tracked road user speeds up at most this [m/s^2], 0.1..15 (a stopped one too)
arrival_position_margin: 1.0       # the true road user may reach this far beyond its tracked box [m], 0..10
arrival_ego_acceleration: 1.5      # the ego's comfortable acceleration through a conflict [m/s^2], 0.1..5
arrival_ego_max_speed: 8.33        # ... up to this speed [m/s], 0.5..40
arrival_ego_rear_overhang: 1.0     # its rear is this far behind base_link: cleared when the rear has left [m], 0..20
arrival_conflict_half_length: 2.0  # the conflict area past the interaction point where the map has no overlap [m], 0..50
arrival_min_margin: 0.5            # go needs the earliest arrival this long after the ego has cleared [s], 0..10
marker_alpha: 0.8
