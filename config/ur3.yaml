# UR3 forward kinematics in product-of-exponentials form (Lynch & Park, Modern Robotics, eq. 4.14), the report's
# numbers. Space frame = ur3_base_link (identity at the UR3 base, z up); joints 1..6 = shoulder_pan_joint,
# shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint. Each screw is [w, v], v = -w x q.
# urdf/alandr.urdf is built from these numbers and test/python/test_urdf.py checks the two agree within 1e-9.
#
# Joint 5: the report prints v5 = [8.5233e-5, 1.1222e-1, 0], which puts the wrist-2 axis at x = -0.112 m while the
# home pose M puts the tool at x = +0.226 m. On a UR3 the wrist-2 axis sits on the tool's side (d4 ~ 0.112 m), so
# that sign is taken as a typo and v5 = [8.5233e-5, -1.1222e-1, 0] is used (axis at x = +0.11222, y = 8.5233e-5).
joints: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint]
screw_axes:   # [wx, wy, wz, vx, vy, vz] per joint
  - [0.0, 0.0, 1.0, 8.5577e-5, -1.246e-4, 0.0]
  - [-1.0, 0.0, 0.0, 0.0, -1.0887e-1, 5.4415e-5]
  - [-1.0, 0.0, 0.0, 0.0, -3.5252e-1, 1.3034e-4]
  - [-1.0, 0.0, 0.0, 0.0, -5.6577e-1, 8.5248e-5]
  - [0.0, 0.0, 1.0, 8.5233e-5, -1.1222e-1, 0.0]
  - [-1.0, 0.0, 0.0, 0.0, -6.5112e-1, 8.5187e-5]
# Home pose of the suction cup (frame suction_cup) in ur3_base_link at zero configuration.
M: [[1.0, 0.0, 0.0, 0.22554], [0.0, 1.0, 0.0, 0.0067162], [0.0, 0.0, 1.0, 0.65112], [0.0, 0.0, 0.0, 1.0]]
end_effector_frame: suction_cup
# Release configuration (rad) from the report.
release_configuration: [0.0, 0.0, 0.0, 0.0, -1.5707963267948966, 0.0]
# camera_optical_frame (z forward, x right, y down) in the suction_cup frame, as urdf/alandr.urdf mounts it
# (camera_link on wrist_3_link 0.07 m along x and 0.045 m along z; test/python/test_urdf.py checks it).
camera_in_tool: [[0.0, 0.0, 1.0, -0.04332], [-1.0, 0.0, 0.0, -0.006631013], [0.0, -1.0, 0.0, 0.045], [0.0, 0.0, 0.0, 1.0]]
