<?xml version="1.0"?>
<!-- The delivery mission headless: navigate.launch (sim + SLAM + planner_node + follower_node) + arm_node +
     blob_detector + task_node (actionlib server "deliver"). With auto_start (default) task_node runs one delivery,
     prints the result and the ground-truth verdict, and exits; it is required, so the launch ends with it.
     roslaunch alandr deliver.launch [world:=FILE] [seed:=N] [mode:=slam] [rate:=R] [record:=false] [gui:=false]
                                     [start_x:=X start_y:=Y start_yaw:=YAW] [auto_start:=true] -->
<launch>
  <arg name="world" default="$(find alandr)/worlds/scene1.yaml"/>
  <arg name="seed" default="0"/>
  <arg name="mode" default="slam"/>
  <arg name="rate" default="3.0"/>
  <arg name="record" default="false"/>
  <arg name="gui" default="false"/>
  <arg name="start_x" default="-2.7"/>
  <arg name="start_y" default="-2.0"/>
  <arg name="start_yaw" default="0.5"/>
  <arg name="auto_start" default="true"/>
  <arg name="controller" default="pd"/>

  <node if="$(eval mode != 'slam')" name="mode_refused" pkg="rostopic" type="rostopic" required="true" output="screen"
        args="echo --once -n 1 /deliver_mode_$(arg mode)_is_not_supported_yet_use_mode_slam"
        launch-prefix="sh -c 'echo deliver.launch: mode:=$(arg mode) is not supported yet, use mode:=slam; exit 2' --"/>

  <group if="$(eval mode == 'slam')">
    <include file="$(find alandr)/launch/navigate.launch">
      <arg name="world" value="$(arg world)"/>
      <arg name="seed" value="$(arg seed)"/>
      <arg name="rate" value="$(arg rate)"/>
      <arg name="start_x" value="$(arg start_x)"/>
      <arg name="start_y" value="$(arg start_y)"/>
      <arg name="start_yaw" value="$(arg start_yaw)"/>
      <arg name="controller" value="$(arg controller)"/>
      <arg name="gui" value="$(arg gui)"/>
    </include>

    <node name="arm_node" pkg="alandr" type="arm_node" output="screen">
      <rosparam command="load" file="$(find alandr)/config/arm.yaml"/>
    </node>
    <node name="blob_detector" pkg="alandr" type="blob_detector" output="screen">
      <rosparam command="load" file="$(find alandr)/config/blob_detector.yaml"/>
    </node>

    <node name="task_node" pkg="alandr" type="task_node" output="screen" required="true">
      <rosparam command="load" file="$(find alandr)/config/task.yaml"/>
      <param name="world" value="$(arg world)"/>
      <param name="auto_start" value="$(arg auto_start)"/>
    </node>
  </group>
</launch>
