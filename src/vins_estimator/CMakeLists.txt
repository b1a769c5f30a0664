cmake_minimum_required(VERSION 3.10)
project(vins_estimator)
# Installed programs (lib/vins_estimator/) and the nodelet library (lib/) find libvins_estimator_core.so through
# $ORIGIN and vins_core's libraries (another colcon prefix) through its link path: no LD_LIBRARY_PATH needed.
set(CMAKE_INSTALL_RPATH "$ORIGIN/..;$ORIGIN")
set(CMAKE_INSTALL_RPATH_USE_LINK_PATH TRUE)

find_package(catkin REQUIRED COMPONENTS vins_core roscpp nodelet pluginlib std_msgs sensor_msgs geometry_msgs
  nav_msgs visualization_msgs tf)
find_package(Ceres REQUIRED)
find_package(Eigen3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d imgcodecs)
find_package(yaml-cpp REQUIRED)  # run_outputs.cpp writes config_used.yaml
vins_cxx_defaults()  # vins_core/cmake/vins_build.cmake

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES vins_estimator_core
  CATKIN_DEPENDS vins_core roscpp)

# ROS-free core. vins_core provides the FeatureFrame contract, IMU types, calibration and YAML loading.
file(GLOB_RECURSE CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/core/*.cpp)
add_library(vins_estimator_core ${CORE_SOURCES})
target_include_directories(vins_estimator_core PUBLIC include ${EIGEN3_INCLUDE_DIR} ${catkin_INCLUDE_DIRS})
target_link_libraries(vins_estimator_core PUBLIC ${catkin_LIBRARIES} Ceres::ceres ${OpenCV_LIBS} yaml-cpp)
# catkin_LIBRARIES above carries vins_core (and roscpp, unused by the core's code).

# Thin ROS shell: nodelet, plain node, publishers.
vins_add_shell_library(vins_estimator_nodelet LIBS vins_estimator_core ${catkin_LIBRARIES})
vins_add_programs(GLOB ${CMAKE_CURRENT_SOURCE_DIR}/src/ros/*_main.cpp SUFFIX _main
  LIBS vins_estimator_nodelet vins_estimator_core ${catkin_LIBRARIES})
vins_add_programs(GLOB ${CMAKE_CURRENT_SOURCE_DIR}/src/tools/*.cpp LIBS vins_estimator_core ${catkin_LIBRARIES})

install(TARGETS vins_estimator_core ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY include/vins_estimator/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
# rostest checker of the ROS outputs (tests/rostest/estimator_outputs.test)
install(PROGRAMS test/check_estimator_outputs.py DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

vins_add_gtests(LIBS vins_estimator_core)
