# Task (issue 7): Python only (src/alandr/task, src/alandr/nodes/task_node.py); pytest files run from
# tools/run_tests.sh. End to end: launch/deliver.launch runs one delivery in scene1 (deliver.test), two in one stack
# (deliver_repeat.test), an unreachable block (deliver_unreachable.test), arm_node killed while the block is carried
# (deliver_arm_killed.test), slam_node killed on the way to the block (deliver_slam_killed.test).
if(CATKIN_ENABLE_TESTING)
  add_rostest(test/ros/deliver.test)
  add_rostest(test/ros/deliver_repeat.test)
  add_rostest(test/ros/deliver_unreachable.test)
  add_rostest(test/ros/deliver_search.test)
  add_rostest(test/ros/deliver_arm_killed.test)
  add_rostest(test/ros/deliver_slam_killed.test)
endif()
