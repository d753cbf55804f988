cmake_minimum_required(VERSION 3.10)
project(alandr)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
add_compile_options(-Wall -Wextra)

# rosbag's CMake config pulls in pluginlib/ament, which runs FindPython3: make it use catkin's Python (the ROS one,
# /usr/bin/python3 on Debian) rather than the first python3 on PATH.
if(PYTHON_EXECUTABLE AND NOT Python3_EXECUTABLE)
  set(Python3_EXECUTABLE ${PYTHON_EXECUTABLE})
endif()

set(ALANDR_CATKIN_COMPONENTS
  roscpp rospy std_msgs std_srvs geometry_msgs sensor_msgs nav_msgs trajectory_msgs visualization_msgs
  actionlib_msgs actionlib tf2 tf2_ros tf2_geometry_msgs tf2_msgs rosgraph_msgs message_filters rosbag cv_bridge
  message_generation)
find_package(catkin REQUIRED COMPONENTS ${ALANDR_CATKIN_COMPONENTS})
find_package(Eigen3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

catkin_python_setup()

# Our own actions and services (control_msgs is not packaged in Debian). Every file in action/ and srv/ is built.
file(GLOB ALANDR_ACTION_FILES RELATIVE ${PROJECT_SOURCE_DIR}/action ${PROJECT_SOURCE_DIR}/action/*.action)
file(GLOB ALANDR_SRV_FILES RELATIVE ${PROJECT_SOURCE_DIR}/srv ${PROJECT_SOURCE_DIR}/srv/*.srv)
if(ALANDR_ACTION_FILES)
  add_action_files(DIRECTORY action FILES ${ALANDR_ACTION_FILES})
endif()
if(ALANDR_SRV_FILES)
  add_service_files(DIRECTORY srv FILES ${ALANDR_SRV_FILES})
endif()
generate_messages(DEPENDENCIES std_msgs geometry_msgs nav_msgs sensor_msgs trajectory_msgs actionlib_msgs)

catkin_package(
  INCLUDE_DIRS include
  CATKIN_DEPENDS message_runtime roscpp rospy std_msgs geometry_msgs sensor_msgs nav_msgs actionlib_msgs
  DEPENDS EIGEN3)

# Python executables: every file in scripts/ is a shim into alandr.nodes / alandr.tools.
file(GLOB ALANDR_SCRIPTS ${PROJECT_SOURCE_DIR}/scripts/*)
catkin_install_python(PROGRAMS ${ALANDR_SCRIPTS} DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch urdf worlds config maps DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
endif()

# Each area (slam, localization, ...) keeps its targets and tests in cmake/areas/<area>.cmake.
# ROS-free core libraries there set per-target include dirs (include/, Eigen) and never ${catkin_INCLUDE_DIRS}.
file(GLOB ALANDR_AREAS ${PROJECT_SOURCE_DIR}/cmake/areas/*.cmake)
list(SORT ALANDR_AREAS)
foreach(area ${ALANDR_AREAS})
  include(${area})
endforeach()
