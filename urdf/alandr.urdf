<?xml version="1.0"?>
<!-- SPDX-License-Identifier: BSD-3-Clause
     ALANDR: Pioneer P3-DX base, Hokuyo URG-04LX lidar, UR3 arm with suction cup and wrist camera. Plain URDF (xacro is
     not packaged in Debian), written directly; simple boxes and cylinders, no meshes.
     Base numbers = config/robot.yaml (base_link on the floor under the axle midpoint, x forward, y left).
     UR3 chain = config/ur3.yaml's screw axes: at zero configuration every UR3 link frame has the rotation of
     ur3_base_link, each revolute joint's origin is a point q_i on screw i's axis (v_i = -w_i x q_i, the point closest
     to the previous joint's) and its axis is w_i, so the URDF chain equals PoE forward kinematics exactly
     (test/python/test_urdf.py). Joint 5: the report prints v5 = (8.5233e-5, 1.1222e-1, 0), which would put the
     wrist-2 axis at x = -0.112 m, away from the tool at x = +0.226 m; on a UR3 wrist 2 sits on the tool's side, so
     v5 = (8.5233e-5, -1.1222e-1, 0) is used: the wrist_2_joint axis is at x = +0.11222, y = 8.5233e-5.
     Axis points q_i in ur3_base_link (m): q1 = (0.0001246 8.5577e-05 0.0); q2 = (0.0001246 5.4415e-05 0.10887); q3 = (0.0001246 0.00013034 0.35252); q4 = (0.0001246 8.5248e-05 0.56577); q5 = (0.11222 8.5233e-05 0.56577); q6 = (0.11222 8.5187e-05 0.65112). -->
<robot name="alandr">
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="red"><color rgba="0.75 0.1 0.1 1"/></material>
  <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="white"><color rgba="0.9 0.9 0.9 1"/></material>

  <link name="base_link">
  </link>
  <link name="chassis">
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><box size="0.42 0.26 0.17"/></geometry>
      <material name="red"/>
    </visual>
    <collision>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><box size="0.42 0.26 0.17"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
      <mass value="9.0"/>
      <inertia ixx="0.072375" ixy="0" ixz="0" iyy="0.153975" iyz="0" izz="0.183"/>
    </inertial>
  </link>
  <joint name="chassis_joint" type="fixed">
    <parent link="base_link"/>
    <child link="chassis"/>
    <origin xyz="-0.03 0.0 0.155" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="left_wheel">
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/>
      <geometry><cylinder radius="0.0975" length="0.037"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/>
      <geometry><cylinder radius="0.0975" length="0.037"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00124532" ixy="0" ixz="0" iyy="0.00237656" iyz="0" izz="0.00124532"/>
    </inertial>
  </link>
  <!-- left wheel: radius 0.0975 m at y = 0.1655 (track 0.331 m); a positive rate drives forward -->
  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="left_wheel"/>
    <origin xyz="0.0 0.1655 0.0975" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
  </joint>
  <link name="right_wheel">
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/>
      <geometry><cylinder radius="0.0975" length="0.037"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/>
      <geometry><cylinder radius="0.0975" length="0.037"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00124532" ixy="0" ixz="0" iyy="0.00237656" iyz="0" izz="0.00124532"/>
    </inertial>
  </link>
  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="right_wheel"/>
    <origin xyz="0.0 -0.1655 0.0975" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
  </joint>
  <link name="caster">
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="6.4e-05" ixy="0" ixz="0" iyy="6.4e-05" iyz="0" izz="6.4e-05"/>
    </inertial>
  </link>
  <joint name="caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="caster"/>
    <origin xyz="-0.2 0.0 0.04" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="laser">
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.025" length="0.04"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.025" length="0.04"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
      <mass value="0.16"/>
      <inertia ixx="0.00016" ixy="0" ixz="0" iyy="0.00016" iyz="0" izz="0.00016"/>
    </inertial>
  </link>
  <!-- Hokuyo URG-04LX: the scan plane is the laser frame's xy plane, 0.19 m above the floor -->
  <joint name="laser_joint" type="fixed">
    <parent link="base_link"/>
    <child link="laser"/>
    <origin xyz="0.2 0.0 0.19" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="ur3_base_link">
    <visual>
      <origin xyz="0.0 0.0 0.01" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.064" length="0.02"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.0 0.0 0.01" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.064" length="0.02"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.0 0.0 0.01" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <joint name="ur3_base_joint" type="fixed">
    <parent link="base_link"/>
    <child link="ur3_base_link"/>
    <origin xyz="0.1 0.0 0.24" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="shoulder_link">
    <visual>
      <origin xyz="0.0 -1.5581e-05 0.054435" rpy="0.0 0.0002862313 -1.5707963267948966"/>
      <geometry><cylinder radius="0.03" length="0.1088700045"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.0 -1.5581e-05 0.054435" rpy="0.0 0.0002862313 -1.5707963267948966"/>
      <geometry><cylinder radius="0.03" length="0.1088700045"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.0 -1.5581e-05 0.054435" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <!-- joint 1: axis w1 = (0.0 0.0 1.0) through q1 = (0.0001246 8.5577e-05 0.0) in ur3_base_link -->
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="ur3_base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0.0001246 8.5577e-05 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="56" velocity="3.14159"/>
  </joint>
  <link name="upper_arm_link">
    <visual>
      <origin xyz="0.0 3.79625e-05 0.121825" rpy="0.0 0.000311615 1.5707963267948966"/>
      <geometry><cylinder radius="0.03" length="0.2436500118"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.0 3.79625e-05 0.121825" rpy="0.0 0.000311615 1.5707963267948966"/>
      <geometry><cylinder radius="0.03" length="0.2436500118"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.0 3.79625e-05 0.121825" rpy="0 0 0"/>
      <mass value="3.4"/>
      <inertia ixx="0.0034" ixy="0" ixz="0" iyy="0.0034" iyz="0" izz="0.0034"/>
    </inertial>
  </link>
  <!-- joint 2: axis w2 = (-1.0 0.0 0.0) through q2 = (0.0001246 5.4415e-05 0.10887) in ur3_base_link -->
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0.0 -3.1162e-05 0.10887" rpy="0.0 0.0 0.0"/>
    <axis xyz="-1.0 0.0 0.0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="56" velocity="3.14159"/>
  </joint>
  <link name="forearm_link">
    <visual>
      <origin xyz="0.0 -2.2546e-05 0.106625" rpy="0.0 0.0002114513 -1.5707963267948966"/>
      <geometry><cylinder radius="0.03" length="0.2132500048"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.0 -2.2546e-05 0.106625" rpy="0.0 0.0002114513 -1.5707963267948966"/>
      <geometry><cylinder radius="0.03" length="0.2132500048"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.0 -2.2546e-05 0.106625" rpy="0 0 0"/>
      <mass value="1.4"/>
      <inertia ixx="0.0014" ixy="0" ixz="0" iyy="0.0014" iyz="0" izz="0.0014"/>
    </inertial>
  </link>
  <!-- joint 3: axis w3 = (-1.0 0.0 0.0) through q3 = (0.0001246 0.00013034 0.35252) in ur3_base_link -->
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="0.0 7.5925e-05 0.24365" rpy="0.0 0.0 0.0"/>
    <axis xyz="-1.0 0.0 0.0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.14159"/>
  </joint>
  <link name="wrist_1_link">
    <visual>
      <origin xyz="0.0560477 -7.5e-09 0.0" rpy="0.0 1.5707963267948966 -1.338e-07"/>
      <geometry><cylinder radius="0.03" length="0.1120954"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.0560477 -7.5e-09 0.0" rpy="0.0 1.5707963267948966 -1.338e-07"/>
      <geometry><cylinder radius="0.03" length="0.1120954"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.0560477 -7.5e-09 0.0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.0008" ixy="0" ixz="0" iyy="0.0008" iyz="0" izz="0.0008"/>
    </inertial>
  </link>
  <!-- joint 4: axis w4 = (-1.0 0.0 0.0) through q4 = (0.0001246 8.5248e-05 0.56577) in ur3_base_link -->
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="0.0 -4.5092e-05 0.21325" rpy="0.0 0.0 0.0"/>
    <axis xyz="-1.0 0.0 0.0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="12" velocity="3.14159"/>
  </joint>
  <link name="wrist_2_link">
    <visual>
      <origin xyz="0.0 -2.3e-08 0.042675" rpy="0.0 5.39e-07 -1.5707963267948966"/>
      <geometry><cylinder radius="0.03" length="0.08535"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.0 -2.3e-08 0.042675" rpy="0.0 5.39e-07 -1.5707963267948966"/>
      <geometry><cylinder radius="0.03" length="0.08535"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.0 -2.3e-08 0.042675" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.0008" ixy="0" ixz="0" iyy="0.0008" iyz="0" izz="0.0008"/>
    </inertial>
  </link>
  <!-- joint 5: axis w5 = (0.0 0.0 1.0) through q5 = (0.11222 8.5233e-05 0.56577) in ur3_base_link (report v5 sign corrected, see the file comment) -->
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0.1120954 -1.5e-08 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="12" velocity="3.14159"/>
  </joint>
  <link name="wrist_3_link">
    <visual>
      <origin xyz="0.05666 0.0033155065 0.0" rpy="0.0 1.5707963267948966 0.0584491713"/>
      <geometry><cylinder radius="0.03" length="0.1135138438"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.05666 0.0033155065 0.0" rpy="0.0 1.5707963267948966 0.0584491713"/>
      <geometry><cylinder radius="0.03" length="0.1135138438"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.05666 0.0033155065 0.0" rpy="0 0 0"/>
      <mass value="0.35"/>
      <inertia ixx="0.00035" ixy="0" ixz="0" iyy="0.00035" iyz="0" izz="0.00035"/>
    </inertial>
  </link>
  <!-- joint 6: axis w6 = (-1.0 0.0 0.0) through q6 = (0.11222 8.5187e-05 0.65112) in ur3_base_link -->
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0.0 -4.6e-08 0.08535" rpy="0.0 0.0 0.0"/>
    <axis xyz="-1.0 0.0 0.0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="12" velocity="3.14159"/>
  </joint>
  <link name="tool0">
  </link>
  <!-- tool0: the UR3 flange, 0.0819 m from the wrist-2 axis along the wrist-3 axis -->
  <joint name="wrist_3_tool0_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="tool0"/>
    <origin xyz="0.0819 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="suction_cup">
    <visual>
      <origin xyz="-0.01571 0.0 0.0" rpy="0.0 1.5707963267948966 0.0"/>
      <geometry><cylinder radius="0.015" length="0.03142"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="-0.01571 0.0 0.0" rpy="0.0 1.5707963267948966 0.0"/>
      <geometry><cylinder radius="0.015" length="0.03142"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="5e-05" ixy="0" ixz="0" iyy="5e-05" iyz="0" izz="5e-05"/>
    </inertial>
  </link>
  <!-- suction_cup at the report's home pose M in ur3_base_link; it approaches along its +x axis -->
  <joint name="suction_cup_joint" type="fixed">
    <parent link="tool0"/>
    <child link="suction_cup"/>
    <origin xyz="0.03142 0.006631013 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="camera_link">
    <visual>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><box size="0.02 0.04 0.03"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><box size="0.02 0.04 0.03"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="3e-05" ixy="0" ixz="0" iyy="3e-05" iyz="0" izz="3e-05"/>
    </inertial>
  </link>
  <!-- camera on the wrist, looking along the suction cup's approach direction (+x) -->
  <joint name="camera_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="camera_link"/>
    <origin xyz="0.07 0.0 0.045" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="camera_optical_frame">
  </link>
  <!-- optical frame: z forward, x right, y down (REP-103) -->
  <joint name="camera_optical_joint" type="fixed">
    <parent link="camera_link"/>
    <child link="camera_optical_frame"/>
    <origin xyz="0.0 0.0 0.0" rpy="-1.5707963267948966 0.0 -1.5707963267948966"/>
  </joint>
</robot>
