<?xml version="1.0"?>
<!-- The delivery mission headless: navigate.launch (sim + SLAM or map_server + localizer, planner_node,
     follower_node) + arm_node + blob_detector + task_node (actionlib server "deliver"). With auto_start (default)
     task_node runs one delivery, prints the result and the ground-truth verdict, and exits; it is required, so the
     launch ends with it.
     roslaunch alandr deliver.launch [world:=FILE] [seed:=N] [mode:=slam|amcl] [rate:=R] [gui:=false]
                                     [record:=false] [bag:=FILE] [result_file:=FILE.json]
                                     [start_x:=X start_y:=Y start_yaw:=YAW]
                                     [controller:=pd|pursuit] [auto_start:=true] [log_dir:=DIR]
     log_dir: follower_node's tracking CSVs go there. -->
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
  <arg name="controller" default="pursuit"/>
  <arg name="bag" default=""/>
  <arg name="result_file" default=""/>
  <arg name="log_dir" default=""/>

  <include file="$(find alandr)/launch/navigate.launch">
    <arg name="world" value="$(arg world)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="mode" value="$(arg mode)"/>
    <arg name="rate" value="$(arg rate)"/>
    <arg name="start_x" value="$(arg start_x)"/>
    <arg name="start_y" value="$(arg start_y)"/>
    <arg name="start_yaw" value="$(arg start_yaw)"/>
    <arg name="controller" value="$(arg controller)"/>
    <arg name="gui" value="$(arg gui)"/>
    <arg name="log_dir" value="$(arg log_dir)"/>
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
    <param name="result_file" value="$(arg result_file)"/>
  </node>

  <!-- record:=true: the topics render_bag and replay_slam.launch read, into output/deliver_<date-time>.bag, or into
       bag:=FILE. roslaunch stops rosbag with SIGINT when the mission ends, and rosbag then closes the bag. -->
  <arg name="record_topics" value="--lz4 /scan /odom /tf /tf_static /clock /ground_truth /map /plan /joint_states
                                   /task/state /sim/block_pose /sim/start_pose /sim/collisions /slam_out_pose /amcl_pose"/>
  <node if="$(eval record and bag == '')" name="record" pkg="rosbag" type="record" output="log"
        args="-o $(find alandr)/output/deliver $(arg record_topics)"/>
  <node if="$(eval record and bag != '')" name="record" pkg="rosbag" type="record" output="log"
        args="-O $(arg bag) $(arg record_topics)"/>
</launch>
