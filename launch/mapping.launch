<?xml version="1.0"?>
<!-- Mapping run in the simulator: sim + SLAM + a mapping route (or keyboard driving), then the map is saved in
     map_server format (MAP_DIR/MAP_NAME.yaml + .pgm, as map_saver writes it) and the map and the SLAM trajectory
     against ground truth as PNG (OUT_DIR/map.png, trajectory.png, trajectory.csv).
     roslaunch alandr mapping.launch [world:=FILE] [seed:=N] [teleop:=false] [route:=YAML] [out_dir:=DIR] [rate:=R]
                                     [map_dir:=DIR] [map_name:=NAME] [duration:=S] [record_bag:=FILE]
     map_dir defaults to the package's maps/, map_name to the world file's `name` (scene1 -> maps/scene1.yaml); the
     map frame is the world frame (SLAM starts at the known start pose), so the file serves navigate.launch mode:=amcl.
     teleop:=true: no route; drive with `rosrun alandr teleop_key` in another terminal, Ctrl-C writes the files.
     record_bag:=FILE also records /scan /tf /tf_static /clock /ground_truth (lz4) for slam_bench (its bag option);
     duration:=S (sim seconds, 0 = until the route is done) ends the run (the map written is the last one fetched,
     at most 10 s old). exit_when_done:=false keeps everything running after the files are written. -->
<launch>
  <arg name="world" default="$(find alandr)/worlds/scene1.yaml"/>
  <arg name="seed" default="0"/>
  <arg name="teleop" default="false"/>
  <arg name="route" default="$(find alandr)/config/mapping_route_scene1.yaml"/>
  <arg name="out_dir" default="$(find alandr)/output/mapping"/>
  <arg name="rate" default="1.0"/>
  <arg name="start_x" default="-2.7"/>
  <arg name="start_y" default="-2.0"/>
  <arg name="start_yaw" default="0.5"/>
  <arg name="record_bag" default=""/>
  <arg name="duration" default="0"/>
  <arg name="map_dir" default="$(find alandr)/maps"/>
  <arg name="map_name" default=""/>
  <arg name="exit_when_done" default="true"/>

  <include file="$(find alandr)/launch/sim.launch">
    <arg name="world" value="$(arg world)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="rate" value="$(arg rate)"/>
    <arg name="duration" value="$(arg duration)"/>
    <arg name="start_x" value="$(arg start_x)"/>
    <arg name="start_y" value="$(arg start_y)"/>
    <arg name="start_yaw" value="$(arg start_yaw)"/>
  </include>
  <include file="$(find alandr)/launch/slam.launch">
    <arg name="start_x" value="$(arg start_x)"/>
    <arg name="start_y" value="$(arg start_y)"/>
    <arg name="start_yaw" value="$(arg start_yaw)"/>
  </include>
  <node unless="$(arg teleop)" name="route_driver" pkg="alandr" type="route_driver" output="screen">
    <rosparam command="load" file="$(arg route)"/>
  </node>
  <node name="slam_recorder" pkg="alandr" type="slam_recorder" output="screen" required="true">
    <param name="out_dir" value="$(arg out_dir)"/>
    <param name="world" value="$(arg world)"/>
    <param name="map_dir" value="$(arg map_dir)"/>
    <param name="map_name" value="$(arg map_name)"/>
    <param name="exit_when_written" value="$(eval exit_when_done and not teleop)"/>
  </node>
  <node if="$(eval arg('record_bag') != '')" name="record" pkg="rosbag" type="record"
        args="-O $(arg record_bag) --lz4 /scan /tf /tf_static /clock /ground_truth"/>
</launch>
