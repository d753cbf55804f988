<?xml version="1.0"?>
<!-- Hector-style SLAM on /scan with the odometry prior from tf odom->base_link; publishes /map, map->odom and
     world->map (identity: with the known start pose, map coincides with world).
     roslaunch alandr slam.launch [start_x:=X start_y:=Y start_yaw:=YAW] [pub_map_odom_transform:=true]
                                  [slam_params:=FILE] [submap_scans:=N] [map_update_thread:=true|false]
     Pass the simulator's start pose (launch/sim.launch args of the same names). slam_params: the parameter file, one
     per sensor kind: config/slam.yaml (the simulated Hokuyo, default) or config/slam_sick180.yaml (a real robot's
     180-degree lidar, the settings of slam_bench on CARMEN logs). submap_scans: when given, overrides the file's (20
     turns on submaps and loop closure, 0 is one growing map: docs/slam.md). map_update_thread: when given, overrides
     the file's (true: the map updates in a thread of their own, off the scan's path; the same poses). -->
<launch>
  <arg name="start_x" default="-2.7"/>
  <arg name="start_y" default="-2.0"/>
  <arg name="start_yaw" default="0.5"/>
  <arg name="scan_topic" default="scan"/>
  <arg name="base_frame" default="base_link"/>
  <arg name="odom_frame" default="odom"/>
  <arg name="map_frame" default="map"/>
  <arg name="pub_map_odom_transform" default="true"/>
  <arg name="pub_world_map_transform" default="true"/>
  <arg name="output_timing" default="false"/>
  <arg name="slam_params" default="$(find alandr)/config/slam.yaml"/>
  <arg name="submap_scans" default=""/>
  <arg name="map_update_thread" default=""/>

  <node name="slam_node" pkg="alandr" type="slam_node" output="screen">
    <rosparam command="load" file="$(arg slam_params)"/>
    <rosparam param="initial_pose" subst_value="true">[$(arg start_x), $(arg start_y), $(arg start_yaw)]</rosparam>
    <param name="scan_topic" value="$(arg scan_topic)"/>
    <param name="base_frame" value="$(arg base_frame)"/>
    <param name="odom_frame" value="$(arg odom_frame)"/>
    <param name="map_frame" value="$(arg map_frame)"/>
    <param name="pub_map_odom_transform" value="$(arg pub_map_odom_transform)"/>
    <param name="pub_world_map_transform" value="$(arg pub_world_map_transform)"/>
    <param name="output_timing" value="$(arg output_timing)"/>
    <param if="$(eval arg('submap_scans') != '')" name="submap_scans" type="int" value="$(arg submap_scans)"/>
    <param if="$(eval arg('map_update_thread') != '')" name="map_update_thread" type="bool"
           value="$(arg map_update_thread)"/>
  </node>
</launch>
