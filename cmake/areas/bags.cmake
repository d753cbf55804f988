# Issue 7, rosbag part: record a drive, replay it into SLAM (launch/replay_slam.launch), compare the maps.
# Python only (src/alandr/figures, src/alandr/tools/render_bag.py, deliver_report.py, src/alandr/nodes/bag_replay_node.py);
# pytest files test/python/test_figures_*.py run from tools/run_tests.sh.
if(CATKIN_ENABLE_TESTING)
  add_rostest(test/ros/record_replay.test)
  # Issue 16: bad bags refused (exit 2), too few scans integrated (exit 1), the fixture replays (exit 0).
  add_rostest(test/ros/replay_bad_bags.test)
endif()
