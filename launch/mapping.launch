<?xml version="1.0"?>
<!-- Mapping run in the simulator: sim + SLAM + a mapping route (or keyboard driving), then the map and the SLAM
     trajectory against ground truth are saved as PNG.
     roslaunch alandr mapping.launch [world:=FILE] [seed:=N] [teleop:=false] [route:=YAML] [out_dir:=DIR] [rate:=R]
     teleop:=true: no route; drive with `rosrun alandr teleop_key` in another terminal, Ctrl-C writes the files.
     record_bag:=FILE also records /scan /tf /tf_static /clock /ground_truth (lz4) for slam_bench (its bag option);
     duration:=S (sim seconds, 0 = until the route is done) ends the run. -->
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
    <param name="exit_when_written" value="$(eval not arg('teleop'))"/>
  </node>
  <node if="$(eval arg('record_bag') != '')" name="record" pkg="rosbag" type="record"
        args="-O $(arg record_bag) --lz4 /scan /tf /tf_static /clock /ground_truth"/>
</launch>
