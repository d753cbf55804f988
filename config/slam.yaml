# slam_node parameters (loaded by launch/slam.launch; slam_bench --param-file reads the same names).
# Defaults live in alandr::slam::SlamParams (include/alandr/slam/hector_slam.h), tuned there for sparse real logs
# (CARMEN Intel/ACES); this file sets what the simulated robot needs: Hokuyo URG-04LX, 683 beams to 5 m at 10 Hz,
# with good wheel odometry. Frames and the start pose are launch args.

# Map
map_resolution: 0.05              # m per cell (finest level)
map_size: 512                     # cells per side; the map grows when the robot nears the edge
map_start_x: 0.5                  # start pose at the map's centre
map_start_y: 0.5
map_multi_res_levels: 3
map_update_distance_thresh: 0.4   # m (hector's default)
map_update_angle_thresh: 0.3      # rad

# Scan
laser_min_dist: 0.1               # m
laser_max_dist: 5.5               # m (the sensor's range_max is 5.0)

# Matching
match_iterations: [10, 10, 10]    # Gauss-Newton steps per level, finest first
match_smoothed_from_level: 3      # dense scans: match on the raw probability on every level, as hector does
prior_weight_trans: 3000.0        # pull towards the odometry prediction, per m^2 (docs/slam.md)
prior_weight_trans_still: 1.0e7   # while the odometry says the robot stood or turned on the spot (docs/slam.md)
match_max_correction_rad: 0.25    # rad; larger corrections of the odometry prediction are rejected
match_rotation_search: 0.0        # rad; 10 Hz scans with good odometry need no extra heading seeds

# Loop closure (submap_scans > 0): fixed windows. A 5 m lidar in a corridor sees repeated walls, and a window grown
# with the travel takes matches of the wrong stretch (worlds/ring.yaml: 3 of 6 closures switched off, slam_loop.test
# failed once in 1); the grown windows are for long-range real logs (config/slam_sick180.yaml)
loop_window_growth_per_m: 0.0
loop_angular_window_rad: 0.5236   # rad

# Timing
map_pub_period: 2.0               # s
