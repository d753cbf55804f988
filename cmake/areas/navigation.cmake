# Issue 4: navigation. Python only (src/alandr/planning, src/alandr/control, src/alandr/nodes/{planner,follower}_node,
# goto; tools bench_planner, plot_tracking): no C++ targets. The integration tests run sim + SLAM + planner + follower
# (one per controller) and judge the final pose by ground truth, so they also need SLAM within its accuracy goal.
if(CATKIN_ENABLE_TESTING)
  foreach(t navigate_pd navigate_pursuit)
    add_rostest(test/ros/${t}.test)
  endforeach()
endif()
