# slam_node parameters for a 180-degree SICK-class lidar on a real robot (the CARMEN logs: 1-degree beams reaching
# tens of metres, wheel odometry that slips). Every value is alandr::slam::SlamParams' default
# (include/alandr/slam/hector_slam.h), which is what `slam_bench --carmen` runs, so a log replayed through the node
# (carmen_to_bag, then replay_slam slam_params:=$(rospack find alandr)/config/slam_sick180.yaml) is mapped with the
# settings the bench figures were measured with. config/slam.yaml is the simulated Hokuyo's file.

# Map
map_resolution: 0.05
map_size: 2048
map_start_x: 0.5
map_start_y: 0.5
map_multi_res_levels: 3
update_factor_free: 0.4
update_factor_occupied: 0.9
map_free_margin_m: 0.0            # m; 0.02 draws walls where they are on synthetic logs, not kept (docs/slam.md)
map_update_distance_thresh: 0.4   # m
map_update_angle_thresh: 0.9      # rad

# Scan
laser_min_dist: 0.4               # m
laser_max_dist: 20.0              # m; far points of real logs are noise, not help

# Matching
logodds_clamp: 10.0
match_smoothed_from_level: 1
match_iterations: [6, 4, 4]       # Gauss-Newton steps per level, finest first
use_odometry_prior: true
huber_delta: 1.0
prior_weight_trans: 30.0          # per m^2
prior_weight_rot: 0.0             # per rad^2
prior_weight_trans_still: 0.0
prior_still_trans_m: 0.002
match_max_correction_m: 1.0
match_max_correction_rad: 0.25
match_max_correction_rad_per_rad: 0.5
match_min_score: 0.0
match_rotation_search: 0.18       # rad: heading seeds for scans 15-20 deg apart
match_rotation_search_step: 0.087
match_rotation_search_margin: 0.02
match_seed_check_margin: 0.02     # a match this far below the prediction's score is redone from it (< 0: off)
match_min_points: 10
map_grow: true
map_edge_margin: 1.0              # m
time_jump_reset_s: 3.0            # s
map_update_thread: false          # integrate scans into the map in a thread of their own (the same poses)

# Submaps
submap_scans: 0                   # map updates between submap starts; 0 = one growing map (hector); see slam_graph.yaml
submap_size: 512                  # cells per side of a new submap

# Back end (loop closure, pose graph; with submap_scans > 0)
loop_closure: true
loop_search_every: 3              # graph nodes between searches
loop_search_distance_m: 4.0       # m: finished submaps with a scan this close are searched
loop_linear_window_m: 2.0         # m
loop_angular_window_rad: 0.7      # rad
loop_window_growth_per_m: 0.05    # m of window per m travelled since the last closure (0: fixed windows)
loop_window_max_scale: 2.0        # the windows grow to at most this times the above
loop_min_score: 0.55
loop_point_spacing_m: 0.2         # m: the search scores the scan thinned to points this far apart
loop_retry_distance_m: 1.5        # m: a submap searched in vain is searched again from this far off ...
loop_retry_angle_rad: 0.5         # rad: ... or turned by this much (0: always)
loop_min_eigen_ratio: 0.05        # a closure must fix both directions of translation
loop_sigma_m: 0.05                # m
loop_sigma_rad: 0.02              # rad
loop_huber_scale: 1.0             # standard deviations
loop_max_chi2: 16.0               # a closure above this after an optimisation is switched off
local_sigma_m: 0.02               # m
local_sigma_rad: 0.005            # rad
optimize_every: 20                # graph nodes between optimisations
map_compose_tolerance_cells: 0.25 # /map moves a finished submap when it is this far off its optimised pose

# Timing
map_pub_period: 2.0               # s
