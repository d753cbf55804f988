# follower_node parameters (loaded by launch/navigate.launch). The defaults live in
# alandr.control.path_controller.FollowerParams and alandr.nodes.follower_node.FollowerNodeParams;
# test/python/test_planning_config.py keeps this file equal to them.

# Frames and loop
global_frame: map
robot_frame: base_link
control_rate_hz: 25.0         # Hz of (sim) time; at sim_node's ~clock_rate (25 Hz) every tick is on a /clock message
log_dir: ''                   # write a tracking CSV per goal here ('' = none)
tf_timeout_s: 0.5             # s without a robot pose before the goal is aborted
scan_timeout_s: 1.0           # s without a scan before the safety check stops the robot
tf_stale_timeout_s: 10.0      # s without an update of a tf link map <- base_link = lost (a killed publisher: at once)
odom_frame: odom              # pose = latest global -> odom composed with the latest odom -> robot
driven_path_rate_hz: 2.0      # Hz of (sim) time the driven_path (rviz) samples the pose; 0 = none

# Controller: 'pd' = the report's equations (1)-(3); 'pursuit' = pure pursuit with corners, no overshoot
controller: pd

# The report's PD law (DESIGN.md equations (1)-(3))
kp: 0.25
kd: 0.5
v_fast: 0.3                   # m/s
v_slow: 0.1                   # m/s, closer than slow_radius_m to the waypoint
slow_radius_m: 0.2
stop_angle_rad: 0.5235987755982988    # pi/6
stop_rate_rad_s: 0.1
waypoint_tolerance_m: 0.05
derivative_filter_s: 0.15     # low-pass time constant of d(theta_e)/dt

# Pursuit law
lookahead_m: 0.4
v_max: 0.3                    # m/s
v_min: 0.04                   # m/s
slow_gain: 1.0                # 1/s
turn_in_place_rad: 0.5
resume_rad: 0.08
corner_angle_rad: 0.25
corner_tolerance_m: 0.02
goal_tolerance_m: 0.03

# Turns in place and the final yaw (both controllers)
turn_gain: 3.0                # rad/s per rad
max_turn_rate: 2.0            # rad/s
min_turn_rate: 0.15           # rad/s
yaw_tolerance_rad: 0.03

# Plan switches (both controllers): a new plan within continue_distance_m of the robot whose direction ahead is at
# most sharp_turn_rad off the heading continues the motion (no stop, no turn in place); otherwise, and always with
# sharp_turn_rad 0, it starts afresh and turns in place first
sharp_turn_rad: 0.5
continue_distance_m: 0.3      # m

# Speed profile (both controllers, alandr.control.speed_profile): braking at profile_accel_mps2 before the goal and
# the vertices the law turns in place at (PD: stop_angle_rad, pursuit: turn_in_place_rad), slower through bends, and
# from clearance_v_min at zero clearance beyond the robot's radius (the planner sends it per waypoint) up to the top
# speed (v_fast, v_max) at clearance_fast_m. false = each law's own speeds (PD: equation (3) as the report has it)
speed_profile: true
profile_accel_mps2: 0.4       # m/s^2
profile_v_floor: 0.05         # m/s
clearance_v_min: 0.15         # m/s
clearance_fast_m: 0.25        # m

# Safety and progress
stop_distance_m: 0.15         # obstacle closer than this ahead of the footprint stops the robot
min_clearance_m: 0.03
progress_timeout_s: 15.0      # s without min_progress_m of progress aborts the goal
min_progress_m: 0.05
