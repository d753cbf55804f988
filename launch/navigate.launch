<?xml version="1.0"?>
<!-- Navigation in the simulator: sim + SLAM + planner_node (A* on the SLAM map) + follower_node (report's PD law or
     pursuit). Send goals with `rosrun alandr goto X Y [YAW]` (option frame: world), rviz's 2D Nav Goal, or the navigate
     action.
     roslaunch alandr navigate.launch [world:=FILE] [seed:=N] [rate:=R] [start_x:=X start_y:=Y start_yaw:=YAW]
                                      [controller:=pd|pursuit] [allow_unknown:=true] [log_dir:=DIR] [gui:=true]
     allow_unknown: plan through cells SLAM has not seen (the area behind an obstacle is unknown at the start) and
     replan when the map reveals obstacles on the path. -->
<launch>
  <arg name="world" default="$(find alandr)/worlds/scene1.yaml"/>
  <arg name="seed" default="0"/>
  <arg name="mode" default="slam"/>
  <arg name="rate" default="1.0"/>
  <arg name="start_x" default="-2.7"/>
  <arg name="start_y" default="-2.0"/>
  <arg name="start_yaw" default="0.5"/>
  <arg name="controller" default="pd"/>
  <arg name="allow_unknown" default="true"/>
  <arg name="log_dir" default=""/>
  <arg name="gui" default="false"/>

  <include file="$(find alandr)/launch/sim.launch">
    <arg name="world" value="$(arg world)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="rate" value="$(arg rate)"/>
    <arg name="start_x" value="$(arg start_x)"/>
    <arg name="start_y" value="$(arg start_y)"/>
    <arg name="start_yaw" value="$(arg start_yaw)"/>
    <arg name="gui" value="$(arg gui)"/>
  </include>
  <node if="$(eval mode != 'slam')" name="mode_refused" pkg="rostopic" type="rostopic" required="true" output="screen"
        args="echo --once -n 1 /navigate_mode_$(arg mode)_is_not_supported_yet_use_mode_slam"
        launch-prefix="sh -c 'echo navigate.launch: mode:=$(arg mode) is not supported yet, use mode:=slam; exit 2' --"/>
  <include if="$(eval mode == 'slam')" file="$(find alandr)/launch/slam.launch">
    <arg name="start_x" value="$(arg start_x)"/>
    <arg name="start_y" value="$(arg start_y)"/>
    <arg name="start_yaw" value="$(arg start_yaw)"/>
  </include>

  <node name="planner_node" pkg="alandr" type="planner_node" output="screen">
    <rosparam command="load" file="$(find alandr)/config/planner.yaml"/>
    <param name="allow_unknown" value="$(arg allow_unknown)"/>
  </node>
  <node name="follower_node" pkg="alandr" type="follower_node" output="screen">
    <rosparam command="load" file="$(find alandr)/config/follower.yaml"/>
    <param name="controller" value="$(arg controller)"/>
    <param name="log_dir" value="$(arg log_dir)"/>
  </node>
</launch>
