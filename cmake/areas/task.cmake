# Task (issue 7): Python only (src/alandr/task, src/alandr/nodes/task_node.py); pytest files run from
# tools/run_tests.sh. End to end: launch/deliver.launch runs one delivery in scene1 (deliver.test).
if(CATKIN_ENABLE_TESTING)
  add_rostest(test/ros/deliver.test)
endif()
