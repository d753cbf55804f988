# ALANDR robot geometry: the one source of these numbers for the simulator, planner, follower and arm.
# urdf/alandr.urdf repeats them (xacro is not packaged in Debian); test/python/test_urdf.py keeps the two equal.
# Frames: base_link lies on the floor (z = 0) under the midpoint of the wheel axle, x forward, y left (REP-103).

# Base: Pioneer P3-DX
wheel_radius: 0.0975          # m
wheel_track: 0.331            # m, distance between the wheel contact points
wheel_width: 0.037            # m
max_wheel_speed: 8.0          # rad/s, about 0.78 m/s at the rim
chassis_size: [0.42, 0.26, 0.17]      # m, box, x y z
chassis_center: [-0.03, 0.0, 0.155]   # m, in base_link (bottom 0.07 m above the floor, top at 0.24 m)
caster_radius: 0.04                   # m, a ball
caster_position: [-0.20, 0.0]         # m, x y in base_link
base_mass: 9.0                        # kg, chassis; each wheel 0.5 kg, the arm is not simulated as mass
# Footprint rectangle for planning and docking (chassis plus wheels), x_min y_min x_max y_max in base_link
footprint: [-0.25, -0.19, 0.22, 0.19]

# Lidar: Hokuyo URG-04LX (angles and ranges are in config/sim.yaml and DESIGN.md)
laser_pose: [0.20, 0.0, 0.19, 0.0]    # m, rad: x y z yaw in base_link; the scan plane is 0.19 m above the floor

# Arm: UR3 on the top plate
ur3_base_pose: [0.10, 0.0, 0.24, 0.0]   # m, rad: x y z yaw of ur3_base_link in base_link
# The arm's envelope in its transit pose, as a rectangle in base_link (x_min y_min x_max y_max), for docking checks
arm_transit_envelope: [-0.05, -0.12, 0.25, 0.12]
