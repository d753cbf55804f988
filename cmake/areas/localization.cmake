# Localisation (issue 6): map_server-format map files, the AMCL-like particle filter core, its bench, and the ROS
# nodes. Core libraries are ROS-free: per-target include dirs (include/, Eigen, OpenCV), never ${catkin_INCLUDE_DIRS}.

# alandr_maps: OccupancyMap + map_server YAML/PGM read/write (std only).
add_library(alandr_maps ${PROJECT_SOURCE_DIR}/src/core/maps/map_file.cpp)
target_include_directories(alandr_maps PUBLIC ${PROJECT_SOURCE_DIR}/include ${EIGEN3_INCLUDE_DIR})
target_link_libraries(alandr_maps PUBLIC alandr_common)
set_target_properties(alandr_maps PROPERTIES POSITION_INDEPENDENT_CODE ON)

# alandr_localization: particle filter, motion and sensor models, KLD, resampling, recovery, clustering, localizer.
file(GLOB ALANDR_LOCALIZATION_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/core/localization/*.cpp)
add_library(alandr_localization ${ALANDR_LOCALIZATION_SOURCES})
target_include_directories(alandr_localization PUBLIC ${PROJECT_SOURCE_DIR}/include ${EIGEN3_INCLUDE_DIR}
  ${OpenCV_INCLUDE_DIRS})
target_link_libraries(alandr_localization PUBLIC alandr_maps alandr_common ${OpenCV_LIBS})
set_target_properties(alandr_localization PROPERTIES POSITION_INDEPENDENT_CODE ON)

# localizer_bench: ROS-free benchmark on CARMEN logs (rosrun alandr localizer_bench --carmen FILE [--out DIR]).
add_executable(localizer_bench ${PROJECT_SOURCE_DIR}/src/tools/localizer_bench.cpp)
target_link_libraries(localizer_bench alandr_localization)
install(TARGETS localizer_bench RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  foreach(test_name
      map_file_test
      motion_model_test
      likelihood_field_test
      particle_filter_test
      localizer_test)
    catkin_add_gtest(${test_name} ${PROJECT_SOURCE_DIR}/test/cpp/${test_name}.cpp)
    if(TARGET ${test_name})
      # catkin_add_gtest links GTest::gtest only; these tests use gtest's main().
      target_link_libraries(${test_name} alandr_localization GTest::gtest_main)
      target_compile_definitions(${test_name} PRIVATE ALANDR_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/test/data"
        ALANDR_MAPS_DIR="${PROJECT_SOURCE_DIR}/maps")
    endif()
  endforeach()
endif()

# ROS nodes: thin wrappers around the cores (they link the cores plus catkin).
add_library(alandr_localization_ros ${PROJECT_SOURCE_DIR}/src/nodes/localizer_node.cpp)
target_include_directories(alandr_localization_ros PUBLIC ${PROJECT_SOURCE_DIR}/include ${catkin_INCLUDE_DIRS})
# Messages <-> core types: alandr_ros (include/alandr/nodes/conversions.h).
target_link_libraries(alandr_localization_ros PUBLIC alandr_localization alandr_ros ${catkin_LIBRARIES})
add_dependencies(alandr_localization_ros ${${PROJECT_NAME}_EXPORTED_TARGETS} ${catkin_EXPORTED_TARGETS})

foreach(node localizer_node map_server map_saver)
  if(node STREQUAL "localizer_node")
    set(node_source ${PROJECT_SOURCE_DIR}/src/nodes/localizer_main.cpp)
  else()
    set(node_source ${PROJECT_SOURCE_DIR}/src/nodes/${node}_main.cpp)
  endif()
  add_executable(${node} ${node_source})
  target_link_libraries(${node} alandr_localization_ros)
  install(TARGETS ${node} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()

if(CATKIN_ENABLE_TESTING)
  # End to end in the simulator on test/data/scene1_world_map: tracking (5 cm / 2 deg over 60 s), global
  # localisation (>= 9 of 10 within 10 cm after 30 s), kidnapping (recovered within 60 s).
  add_rostest(test/ros/localization_tracking.test)
  add_rostest(test/ros/localization_global.test)
  add_rostest(test/ros/localization_kidnap.test)
  # Issue 16: stale scans on /scan are dropped, never a tf buffer clear.
  add_rostest(test/ros/localization_stale_scans.test)
  # A looping bag (rosbag play -l): the clock and the odometry jump back at each pass; both passes tracked.
  add_rostest(test/ros/localization_looping_bag.test)
  # mapping.launch writes a map_server map (short route, temp folder): loads in map_files and map_server, equals the
  # SLAM map, occupied cells on real surfaces.
  add_rostest(test/ros/mapping_save.test)
  # One full delivery in amcl mode (deliver.launch mode:=amcl on maps/scene1.yaml), judged from ground truth.
  add_rostest(test/ros/deliver_amcl.test)
endif()
