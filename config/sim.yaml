# sim_node parameters (loaded by launch/sim.launch). Defaults live in alandr.sim.simulator.SimParams; this file
# repeats only what a user is likely to change. world, seed, rate, duration and the start pose are launch args.

# Physics
physics_step: 0.01          # s, ODE step (exact dWorldStep solver)
max_wheel_torque: 3.0       # N m, wheel motor torque limit
# wheel_radius / wheel_track / max_wheel_speed: unset = config/robot.yaml (the same values drive model and odometry)

# Lidar
lidar_rate: 10.0            # Hz of sim time
lidar_noise: 0.01           # m, Gaussian range noise std

# Odometry
odom_rate: 25.0             # Hz of sim time (/odom, tf odom->base_link, /ground_truth, suction/state)
joint_state_rate: 10.0      # Hz of sim time (/joint_states, so robot_state_publisher's tf of the arm and wheels)
clock_rate: 25.0            # Hz of sim time (/clock; also sent with every other message)
odom_noise: 0.0             # relative std of each wheel angle increment, on top of real wheel slip
cmd_timeout: 0.5            # s without /cmd_vel before the wheels stop

# Placement and logging
placement_margin: 0.05      # m, clearance of random robot/block poses from obstacles
rtf_log_period: 10.0        # s of sim time between real-time-factor log lines

# Arm, suction cup and wrist camera
arm_kp: 15.0                # 1/s, joint position servo gain (velocity/acceleration limits: config/ur3.yaml)
suction_range: 0.003        # m, the cup seals on the block's top face from this far above it
camera_rate: 5.0            # Hz of sim time (rendered only while camera/image_raw or camera_info has subscribers)
camera_width: 320           # px
camera_height: 240          # px
camera_hfov: 1.0471975512   # rad, horizontal field of view (60 deg): fx = fy = 277.13, cx = 159.5, cy = 119.5
camera_noise: 2.0           # grey levels, Gaussian pixel noise std
