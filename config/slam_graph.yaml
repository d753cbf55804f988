# Graph SLAM on: submaps and loop closure behind the Hector-style front end (docs/slam.md#submaps-and-loop-closure-graphslam).
# Loaded over a sensor's file: slam_bench --param-file config/slam_graph.yaml (over the SlamParams defaults, which are
# config/slam_sick180.yaml), or slam.launch / replay_slam.launch submap_scans:=20. The loop_* and local_* defaults
# (include/alandr/slam/hector_slam.h, docs/ros_api.md#slam_node) apply.
submap_scans: 20
# The map updates (and new submaps' grids) off the scan's path, in a thread of their own: the same poses, and a time
# per scan on the scan's path that no longer jumps with every map update (docs/slam.md#map-updates-in-a-thread).
map_update_thread: true
