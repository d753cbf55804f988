<?xml version="1.0"?>
<!-- The simulator alone: sim_node (ODE world, lidar, odometry, /clock) and robot_state_publisher (URDF tf).
     roslaunch alandr sim.launch [world:=FILE] [seed:=N] [rate:=R] [duration:=S] [gui:=true]
                                 [start_x:=X start_y:=Y start_yaw:=YAW | random_start:=true]
     rate 0 = as fast as possible (headless); duration > 0 = sim seconds after which everything exits 0. -->
<launch>
  <arg name="world" default="$(find alandr)/worlds/scene1.yaml"/>
  <arg name="seed" default="0"/>
  <arg name="rate" default="1.0"/>
  <arg name="duration" default="0"/>
  <arg name="gui" default="false"/>
  <!-- Known start pose of base_link in world (inside scene1's robot_start, non-zero yaw); pass the same values to
       SLAM's initial pose. random_start:=true draws it from the world's robot_start with the seed instead. -->
  <arg name="start_x" default="-2.7"/>
  <arg name="start_y" default="-2.0"/>
  <arg name="start_yaw" default="0.5"/>
  <arg name="random_start" default="false"/>

  <param name="use_sim_time" value="true"/>
  <param name="robot_description" textfile="$(find alandr)/urdf/alandr.urdf"/>

  <node name="sim_node" pkg="alandr" type="sim_node" output="screen" required="true">
    <rosparam command="load" file="$(find alandr)/config/sim.yaml"/>
    <param name="world" value="$(arg world)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="rate" value="$(arg rate)"/>
    <param name="duration" value="$(arg duration)"/>
    <param name="start_x" value="$(arg start_x)" unless="$(arg random_start)"/>
    <param name="start_y" value="$(arg start_y)" unless="$(arg random_start)"/>
    <param name="start_yaw" value="$(arg start_yaw)" unless="$(arg random_start)"/>
  </node>

  <node name="robot_state_publisher" pkg="robot_state_publisher" type="robot_state_publisher">
    <param name="publish_frequency" value="50.0"/>
  </node>

  <node if="$(arg gui)" name="rviz" pkg="rviz" type="rviz" args="-d $(find alandr)/config/alandr.rviz -f odom"/>
</launch>
