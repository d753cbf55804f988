# ROS-free shared C++ pieces (issue 3): Pose2D/angles (header-only), CARMEN log reader, trajectory metrics.
# Target: alandr_common. Include dirs: include/ + Eigen only (no catkin include dirs: a ROS header fails to compile).
find_package(ZLIB REQUIRED)

add_library(alandr_common
  ${PROJECT_SOURCE_DIR}/src/core/io/carmen.cpp
  ${PROJECT_SOURCE_DIR}/src/core/eval/trajectory_metrics.cpp)
target_include_directories(alandr_common PUBLIC ${PROJECT_SOURCE_DIR}/include ${EIGEN3_INCLUDE_DIR})
target_link_libraries(alandr_common PUBLIC ZLIB::ZLIB)
set_target_properties(alandr_common PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(carmen_test ${PROJECT_SOURCE_DIR}/test/cpp/carmen_test.cpp)
  if(TARGET carmen_test)
    target_link_libraries(carmen_test alandr_common GTest::gtest_main)  # catkin links GTest::gtest only
    target_compile_definitions(carmen_test PRIVATE ALANDR_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/test/data")
  endif()
  catkin_add_gtest(trajectory_metrics_test ${PROJECT_SOURCE_DIR}/test/cpp/trajectory_metrics_test.cpp)
  if(TARGET trajectory_metrics_test)
    target_link_libraries(trajectory_metrics_test alandr_common GTest::gtest_main)
  endif()
endif()

if(CATKIN_ENABLE_TESTING)
  # ScanClock (include/alandr/common/scan_clock.h): stale scans vs the clock going back (slam_node, localizer_node).
  catkin_add_gtest(scan_clock_test ${PROJECT_SOURCE_DIR}/test/cpp/scan_clock_test.cpp)
  if(TARGET scan_clock_test)
    target_include_directories(scan_clock_test PRIVATE ${PROJECT_SOURCE_DIR}/include)
    target_link_libraries(scan_clock_test GTest::gtest_main)
  endif()
endif()
