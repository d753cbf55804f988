<?xml version="1.0"?>
<!-- Replay a bag into slam_node alone and save the map it builds, then exit.
     rosrun alandr replay_slam FILE [out_dir:=DIR] [rate:=3] ...   (the same arguments; exits with the replay's status)
     roslaunch alandr replay_slam.launch bag:=FILE [out_dir:=DIR] [rate:=3] [ground_truth:=false]
                                         [start_x:=X start_y:=Y start_yaw:=YAW] [odom_frame:=odom base_frame:=base_link]
                                         [min_scan_fraction:=0.5] [status_file:=FILE] [slam_params:=FILE] [submap_scans:=N]
                                         [map_update_thread:=true|false]
     bag_replay first checks the bag (messages on /scan; tf odom_frame -> base_frame and base_frame -> the scans' frame in
     /tf or /tf_static) and refuses it with a message naming what is missing; a replay in which SLAM integrated fewer
     than min_scan_fraction of the bag's scans fails. roslaunch exits 0 either way: the status is bag_replay's (0 ok, 1
     failed, 2 bag refused), written to status_file, which `rosrun alandr replay_slam` reads and exits with.
     rosbag play (clock from the bag; started paused, bag_replay starts it) plays only /scan, /tf and /tf_static (and /ground_truth with ground_truth:=true);
     bag_replay passes the bag's tf on without the transforms touching map (the recorded SLAM's map -> odom and
     world -> map: the replayed slam_node makes its own) and each scan after the tf of its time, and, once the bag has been played, writes
     DIR/map.yaml + map.pgm (map_saver format), DIR/map.png and DIR/map_trajectory.csv (SLAM's pose at every scan). The bag's /map is never played. slam_node runs
     with slam.launch's parameters (slam_params: config/slam.yaml, or config/slam_sick180.yaml for a log converted with
     carmen_to_bag); its start pose is start_x/y/yaw when given, else the bag's /sim/start_pose,
     else slam.launch's default. out_dir "" = FILE without .bag plus "_replay". -->
<launch>
  <arg name="bag"/>
  <arg name="out_dir" default=""/>
  <arg name="rate" default="3.0"/>
  <arg name="ground_truth" default="false"/>
  <arg name="start_x" default=""/>
  <arg name="start_y" default=""/>
  <arg name="start_yaw" default=""/>
  <arg name="map_name" default="map"/>
  <arg name="odom_frame" default="odom"/>
  <arg name="base_frame" default="base_link"/>
  <arg name="min_scan_fraction" default="0.5"/>
  <arg name="status_file" default=""/>
  <arg name="slam_params" default="$(find alandr)/config/slam.yaml"/>
  <arg name="submap_scans" default=""/>
  <arg name="map_update_thread" default=""/>
  <!-- nodes run in ROS_HOME: a relative bag or out_dir is taken relative to the shell's working directory -->
  <arg name="bag_path" value="$(eval bag if bag.startswith('/') else env('PWD') + '/' + bag)"/>
  <arg name="dir_given" value="$(eval out_dir if out_dir else (bag_path[:-4] if bag_path.endswith('.bag') else bag_path) + '_replay')"/>
  <arg name="dir" value="$(eval dir_given if dir_given.startswith('/') else env('PWD') + '/' + dir_given)"/>

  <arg name="gt_topic" value="$(eval '/ground_truth' if ground_truth else '')"/>

  <param name="use_sim_time" value="true"/>

  <include file="$(find alandr)/launch/slam.launch">
    <arg name="odom_frame" value="$(arg odom_frame)"/>
    <arg name="base_frame" value="$(arg base_frame)"/>
    <arg name="slam_params" value="$(arg slam_params)"/>
    <arg name="submap_scans" value="$(arg submap_scans)"/>
    <arg name="map_update_thread" value="$(arg map_update_thread)"/>
  </include>
  <!-- scans come in bursts when the tf relay lags: a longer MessageFilter queue than slam.launch's 5 drops none -->
  <param name="slam_node/scan_subscriber_queue_size" value="100"/>
  <param name="slam_node/initial_pose" type="yaml"
         command="$(find alandr)/scripts/bag_start_pose $(arg bag_path) --x=$(arg start_x) --y=$(arg start_y) --yaw=$(arg start_yaw)"/>

  <node name="bag_replay" pkg="alandr" type="bag_replay" output="screen" required="true">
    <param name="bag" value="$(arg bag_path)"/>
    <param name="status_file" value="$(arg status_file)"/>
    <param name="min_scan_fraction" value="$(arg min_scan_fraction)"/>
    <param name="odom_frame" value="$(arg odom_frame)"/>
    <param name="base_frame" value="$(arg base_frame)"/>
    <param name="out_dir" value="$(arg dir)"/>
    <param name="map_name" value="$(arg map_name)"/>
    <param name="ground_truth" value="$(arg ground_truth)"/>
  </node>

  <node name="replay_player" pkg="rosbag" type="play" output="log"
        args="--clock --quiet --pause -r $(arg rate) $(arg bag_path) --topics /scan /tf /tf_static $(arg gt_topic)">
    <remap from="/tf" to="/bag/tf"/>
    <remap from="/tf_static" to="/bag/tf_static"/>
    <remap from="/scan" to="/bag/scan"/>
  </node>
</launch>
