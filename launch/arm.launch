<?xml version="1.0"?>
<!-- The simulator with the arm stack: sim.launch + arm_node (actionlib server "arm") + blob_detector.
     roslaunch alandr arm.launch [world:=FILE] [seed:=N] [rate:=R] [duration:=S] [gui:=true]
                                 [start_x:=X start_y:=Y start_yaw:=YAW | random_start:=true] -->
<launch>
  <arg name="world" default="$(find alandr)/worlds/scene1.yaml"/>
  <arg name="seed" default="0"/>
  <arg name="rate" default="1.0"/>
  <arg name="duration" default="0"/>
  <arg name="gui" default="false"/>
  <arg name="start_x" default="-2.7"/>
  <arg name="start_y" default="-2.0"/>
  <arg name="start_yaw" default="0.5"/>
  <arg name="random_start" default="false"/>

  <include file="$(find alandr)/launch/sim.launch">
    <arg name="world" value="$(arg world)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="rate" value="$(arg rate)"/>
    <arg name="duration" value="$(arg duration)"/>
    <arg name="gui" value="$(arg gui)"/>
    <arg name="start_x" value="$(arg start_x)"/>
    <arg name="start_y" value="$(arg start_y)"/>
    <arg name="start_yaw" value="$(arg start_yaw)"/>
    <arg name="random_start" value="$(arg random_start)"/>
  </include>

  <node name="arm_node" pkg="alandr" type="arm_node" output="screen">
    <rosparam command="load" file="$(find alandr)/config/arm.yaml"/>
  </node>

  <node name="blob_detector" pkg="alandr" type="blob_detector" output="screen">
    <rosparam command="load" file="$(find alandr)/config/blob_detector.yaml"/>
  </node>
</launch>
