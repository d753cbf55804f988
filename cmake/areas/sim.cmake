# Simulator (issue 2): Python only (src/alandr/sim, src/alandr/nodes/sim_node.py); its pytest files run from
# tools/run_tests.sh. End-to-end checks: launch/sim.launch (sim.test) and sim_node's exit status (sim_exit.test).
if(CATKIN_ENABLE_TESTING)
  add_rostest(test/ros/sim.test)
  add_rostest(test/ros/sim_exit.test)
endif()
