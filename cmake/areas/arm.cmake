# Arm (issue 5): Python only (src/alandr/arm, src/alandr/vision, src/alandr/nodes/{arm_node,blob_detector_node}.py);
# pytest files run from tools/run_tests.sh. End to end: launch/arm.launch picks and places 20 blocks (arm.test);
# arm_node alone serves only once joint_states arrive (arm_waits.test).
if(CATKIN_ENABLE_TESTING)
  add_rostest(test/ros/arm.test)
  add_rostest(test/ros/arm_waits.test)
endif()
