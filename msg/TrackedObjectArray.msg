# Road users at one instant, in a fixed frame (map or odom).
Header header
string source                     # e.g. "lidar_tracker", "ground_truth"
TrackedObject[] objects
