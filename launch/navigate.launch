<?xml version="1.0"?>
<!-- Navigation in the simulator: sim + SLAM (mode:=slam) or map_server + localizer_node on a saved map (mode:=amcl)
     + planner_node (A* on /map) + follower_node (report's PD law or pursuit). Send goals with
     `rosrun alandr goto X Y [YAW]` (option frame: world), rviz's 2D Nav Goal, or the navigate action.
     roslaunch alandr navigate.launch [world:=FILE] [seed:=N] [mode:=slam|amcl] [map:=FILE.yaml] [rate:=R]
                                      [start_x:=X start_y:=Y start_yaw:=YAW] [controller:=pd|pursuit]
                                      [allow_unknown:=true] [log_dir:=DIR] [gui:=true]
     allow_unknown: plan through cells the map does not know (with SLAM the area behind an obstacle is unknown at the
     start) and replan when the map reveals obstacles on the path.
     mode:=amcl: map_server serves map (default maps/scene1.yaml, saved by mapping.launch) and publishes the static
     identity world -> map; localizer_node starts at the start pose and owns map -> odom. The map's frame must be the
     world frame, as for every map mapping.launch (SLAM given the start pose) or map_from_world writes. -->
<launch>
  <arg name="world" default="$(find alandr)/worlds/scene1.yaml"/>
  <arg name="seed" default="0"/>
  <arg name="mode" default="slam"/>
  <arg name="map" default="$(find alandr)/maps/scene1.yaml"/>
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
  <node if="$(eval mode not in ('slam', 'amcl'))" name="mode_refused" pkg="rostopic" type="rostopic" required="true"
        output="screen" args="echo --once -n 1 /navigate_mode_$(arg mode)_is_unknown_use_slam_or_amcl"
        launch-prefix="sh -c 'echo navigate.launch: unknown mode:=$(arg mode), use mode:=slam or mode:=amcl; exit 2' --"/>
  <include if="$(eval mode == 'slam')" file="$(find alandr)/launch/slam.launch">
    <arg name="start_x" value="$(arg start_x)"/>
    <arg name="start_y" value="$(arg start_y)"/>
    <arg name="start_yaw" value="$(arg start_yaw)"/>
  </include>
  <group if="$(eval mode == 'amcl')">
    <include file="$(find alandr)/launch/localization.launch">
      <arg name="map" value="$(arg map)"/>
      <arg name="initial_pose_x" value="$(arg start_x)"/>
      <arg name="initial_pose_y" value="$(arg start_y)"/>
      <arg name="initial_pose_a" value="$(arg start_yaw)"/>
      <arg name="world_frame" value="world"/>
    </include>
    <!-- task_node (deliver.launch) waits for a map stamped after its goal started, i.e. one SLAM made for this
         mission; map_server's map is older and never changes: accept it. -->
    <param name="/task_node/static_map" value="true"/>
  </group>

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
