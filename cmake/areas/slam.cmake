# Issue 3: Hector-style SLAM. ROS-free core alandr_slam (include/ + Eigen + Ceres), slam_bench, slam_node, tests.
# Every source of the two folders (src/core/<part>/ mirrors include/alandr/<part>/).
# Ceres (Debian's libceres-dev: 2.1 on Debian 12, 2.2 on Debian 13; both export Ceres::ceres) for the pose graph.
# PRIVATE: no Ceres type appears in a header. Debian 12's CeresTargets.cmake imports the static libceres.a, which is
# then linked into the shared alandr_slam (its objects are position-independent).
find_package(Ceres REQUIRED)
file(GLOB ALANDR_SLAM_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/core/slam/*.cpp
  ${PROJECT_SOURCE_DIR}/src/core/grid/*.cpp)
add_library(alandr_slam ${ALANDR_SLAM_SOURCES})
target_include_directories(alandr_slam PUBLIC ${PROJECT_SOURCE_DIR}/include ${EIGEN3_INCLUDE_DIR})
target_link_libraries(alandr_slam PUBLIC alandr_common PRIVATE Ceres::ceres)
set_target_properties(alandr_slam PROPERTIES POSITION_INDEPENDENT_CODE ON)
# A shared library (catkin: BUILD_SHARED_LIBS) otherwise calls its own exported functions through the PLT and may
# not inline them (the ray walk calls the cell updates per beam); same numbers, no interposition of our symbols.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(alandr_slam PRIVATE -fno-semantic-interposition)
endif()

set(ALANDR_SLAM_GTESTS occupancy_grid_test scan_matcher_test scan_filter_test hector_slam_test correlative_matcher_test
  pose_graph_test graph_slam_test)

if(NOT ALANDR_DEV_NO_ROS)
  # ROS side shared by the C++ nodes and slam_bench: the message conversions (nodes/conversions.h: SLAM's and the
  # localiser's types) and the bag reader. Then slam_node and the bench with bag support.
  add_library(alandr_ros
    ${PROJECT_SOURCE_DIR}/src/nodes/conversions.cpp
    ${PROJECT_SOURCE_DIR}/src/nodes/bag_scans.cpp)
  target_include_directories(alandr_ros PUBLIC ${PROJECT_SOURCE_DIR}/include ${catkin_INCLUDE_DIRS})
  target_link_libraries(alandr_ros PUBLIC alandr_slam alandr_localization ${catkin_LIBRARIES})

  add_executable(slam_node ${PROJECT_SOURCE_DIR}/src/nodes/slam_main.cpp ${PROJECT_SOURCE_DIR}/src/nodes/slam_node.cpp)
  target_include_directories(slam_node PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(slam_node alandr_ros ${catkin_LIBRARIES})
  add_dependencies(slam_node ${${PROJECT_NAME}_EXPORTED_TARGETS} ${catkin_EXPORTED_TARGETS})

  add_executable(slam_bench ${PROJECT_SOURCE_DIR}/src/tools/slam_bench.cpp)
  target_compile_definitions(slam_bench PRIVATE ALANDR_SLAM_BENCH_ROSBAG
    ALANDR_SLAM_NODE_CONFIG="${PROJECT_SOURCE_DIR}/config/slam.yaml")
  target_include_directories(slam_bench PRIVATE ${OpenCV_INCLUDE_DIRS} ${catkin_INCLUDE_DIRS})
  target_link_libraries(slam_bench alandr_ros ${OpenCV_LIBS} ${catkin_LIBRARIES})

  install(TARGETS slam_node slam_bench RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  install(TARGETS alandr_common alandr_slam alandr_ros
    ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION} LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
  list(APPEND ALANDR_SLAM_GTESTS conversions_test)
else()
  # Developer build without ROS (CARMEN only).
  add_executable(slam_bench ${PROJECT_SOURCE_DIR}/src/tools/slam_bench.cpp)
  target_include_directories(slam_bench PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(slam_bench alandr_slam ${OpenCV_LIBS})
endif()

if(CATKIN_ENABLE_TESTING)
  foreach(t ${ALANDR_SLAM_GTESTS})
    if(EXISTS ${PROJECT_SOURCE_DIR}/test/cpp/${t}.cpp)
      catkin_add_gtest(${t} ${PROJECT_SOURCE_DIR}/test/cpp/${t}.cpp)
      if(TARGET ${t})
        if(t STREQUAL "conversions_test")
          target_link_libraries(${t} alandr_ros GTest::gtest_main)
        else()
          target_link_libraries(${t} alandr_slam GTest::gtest_main)  # catkin links GTest::gtest only
        endif()
        target_compile_definitions(${t} PRIVATE ALANDR_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
      endif()
    endif()
  endforeach()
  foreach(rt slam_scene1 slam_tf_wait slam_loop)
    if(EXISTS ${PROJECT_SOURCE_DIR}/test/ros/${rt}.test AND NOT ALANDR_DEV_NO_ROS)
      add_rostest(${PROJECT_SOURCE_DIR}/test/ros/${rt}.test)
    endif()
  endforeach()
endif()
