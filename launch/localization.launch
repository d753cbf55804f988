<?xml version="1.0"?>
<!-- Localisation on a saved map: map_server serves MAP (map_server YAML + PGM), localizer_node (AMCL-like) tracks
     the robot in it and publishes map -> odom.
     roslaunch alandr localization.launch map:=FILE.yaml [initial_pose_x:=X initial_pose_y:=Y initial_pose_a:=YAW]
                                          [map_server:=false] [scan:=TOPIC] [random_seed:=N]
     The initial pose is base_link's pose in the map frame (for a map saved by a mapping run: the pose relative to
     where that run's SLAM started). map_server:=false uses a /map (and static_map) someone else serves.
     world_frame:=world also has map_server publish the static identity world -> map (the map frame is the world frame,
     as for maps saved by mapping.launch). -->
<launch>
  <arg name="map" default="$(find alandr)/maps/scene1.yaml"/>
  <arg name="map_server" default="true"/>
  <arg name="initial_pose_x" default="0.0"/>
  <arg name="initial_pose_y" default="0.0"/>
  <arg name="initial_pose_a" default="0.0"/>
  <arg name="initial_cov_xx" default="0.01"/>
  <arg name="initial_cov_yy" default="0.01"/>
  <arg name="initial_cov_aa" default="0.01"/>
  <arg name="scan" default="scan"/>
  <arg name="global_frame_id" default="map"/>
  <arg name="odom_frame_id" default="odom"/>
  <arg name="base_frame_id" default="base_link"/>
  <arg name="random_seed" default="42"/>
  <arg name="world_frame" default=""/>

  <node if="$(arg map_server)" name="map_server" pkg="alandr" type="map_server" args="$(arg map)">
    <param name="frame_id" value="$(arg global_frame_id)"/>
    <param name="world_frame" value="$(arg world_frame)"/>
  </node>

  <node name="localizer_node" pkg="alandr" type="localizer_node" output="screen">
    <rosparam command="load" file="$(find alandr)/config/localizer.yaml"/>
    <remap from="scan" to="$(arg scan)"/>
    <param name="global_frame_id" value="$(arg global_frame_id)"/>
    <param name="odom_frame_id" value="$(arg odom_frame_id)"/>
    <param name="base_frame_id" value="$(arg base_frame_id)"/>
    <param name="initial_pose_x" value="$(arg initial_pose_x)"/>
    <param name="initial_pose_y" value="$(arg initial_pose_y)"/>
    <param name="initial_pose_a" value="$(arg initial_pose_a)"/>
    <param name="initial_cov_xx" value="$(arg initial_cov_xx)"/>
    <param name="initial_cov_yy" value="$(arg initial_cov_yy)"/>
    <param name="initial_cov_aa" value="$(arg initial_cov_aa)"/>
    <param name="random_seed" value="$(arg random_seed)"/>
  </node>
</launch>
