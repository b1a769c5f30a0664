cmake_minimum_required(VERSION 3.10)
project(vins_estimator)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# Installed programs (lib/vins_estimator/) and the nodelet library (lib/) find libvins_estimator_core.so through
# $ORIGIN and vins_core's libraries (another colcon prefix) through its link path: no LD_LIBRARY_PATH needed.
set(CMAKE_INSTALL_RPATH "$ORIGIN/..;$ORIGIN")
set(CMAKE_INSTALL_RPATH_USE_LINK_PATH TRUE)

find_package(catkin REQUIRED COMPONENTS vins_core roscpp nodelet pluginlib std_msgs sensor_msgs geometry_msgs
  nav_msgs visualization_msgs tf rosbag cv_bridge)
find_package(Ceres REQUIRED)
find_package(Eigen3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d imgcodecs)
find_package(yaml-cpp REQUIRED)  # run_outputs.cpp writes config_used.yaml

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

file(GLOB ROS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/ros/*.cpp)
list(FILTER ROS_SOURCES EXCLUDE REGEX ".*_main\\.cpp$")
if(ROS_SOURCES)
  add_library(vins_estimator_nodelet ${ROS_SOURCES})
  target_include_directories(vins_estimator_nodelet PUBLIC include ${catkin_INCLUDE_DIRS})
  target_link_libraries(vins_estimator_nodelet vins_estimator_core ${catkin_LIBRARIES})
  install(TARGETS vins_estimator_nodelet LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
endif()
file(GLOB MAIN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/ros/*_main.cpp)
foreach(src ${MAIN_SOURCES})
  get_filename_component(exe ${src} NAME_WE)
  string(REGEX REPLACE "_main$" "" exe ${exe})
  add_executable(${exe} ${src})
  target_link_libraries(${exe} vins_estimator_nodelet vins_estimator_core ${catkin_LIBRARIES})
  install(TARGETS ${exe} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()
file(GLOB TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/tools/*.cpp)
foreach(src ${TOOL_SOURCES})
  get_filename_component(exe ${src} NAME_WE)
  add_executable(${exe} ${src})
  target_link_libraries(${exe} vins_estimator_core ${catkin_LIBRARIES})
  install(TARGETS ${exe} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()

install(TARGETS vins_estimator_core ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY include/vins_estimator/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
# rostest checker of the ROS outputs (tests/rostest/estimator_outputs.test)
install(PROGRAMS test/check_estimator_outputs.py DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(GTest REQUIRED)
  file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*_test.cpp)
  foreach(src ${TEST_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    set(tgt ${PROJECT_NAME}_${name}_gtest)
    add_executable(${tgt} ${src})
    target_link_libraries(${tgt} vins_estimator_core GTest::gtest GTest::gtest_main pthread)
    target_compile_definitions(${tgt} PRIVATE VINS_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../..")
    set_target_properties(${tgt} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/gtest)
  endforeach()
endif()
