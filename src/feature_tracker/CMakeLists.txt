cmake_minimum_required(VERSION 3.10)
project(feature_tracker)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

find_package(catkin REQUIRED COMPONENTS vins_core roscpp nodelet pluginlib std_msgs sensor_msgs geometry_msgs cv_bridge
  image_transport)
find_package(OpenCV REQUIRED COMPONENTS core imgproc video calib3d features2d highgui imgcodecs)
find_package(Eigen3 REQUIRED)
find_package(yaml-cpp REQUIRED)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES feature_tracker_core
  CATKIN_DEPENDS vins_core roscpp sensor_msgs std_msgs geometry_msgs
  DEPENDS OpenCV)

# ROS-free core: detection, prediction, stereo matching, RANSAC, tracker, config. Camera models, calibration and
# the FeatureFrame come from vins_core (its exported libraries also carry vins_core_ros, unused by this code).
file(GLOB CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/core/*.cpp)
add_library(feature_tracker_core ${CORE_SOURCES})
target_include_directories(feature_tracker_core PUBLIC include ${EIGEN3_INCLUDE_DIR} ${OpenCV_INCLUDE_DIRS}
  ${vins_core_INCLUDE_DIRS})
target_link_libraries(feature_tracker_core PUBLIC ${vins_core_LIBRARIES} ${OpenCV_LIBS} yaml-cpp)

# Installed binaries (lib/feature_tracker/*) and the nodelet library (lib/) find libfeature_tracker_core.so in lib/
# through $ORIGIN and vins_core's (another colcon prefix) through its link path, without LD_LIBRARY_PATH; the
# build-tree RPATH stays CMake's absolute one.
set(CMAKE_INSTALL_RPATH_USE_LINK_PATH TRUE)
file(RELATIVE_PATH FT_BIN_TO_LIB /${CATKIN_PACKAGE_BIN_DESTINATION} /${CATKIN_GLOBAL_LIB_DESTINATION})
set(FT_BIN_RPATH "$ORIGIN/${FT_BIN_TO_LIB}")
set(FT_LIB_RPATH "$ORIGIN")

# Thin ROS shell: nodelet, plain node, message conversion.
file(GLOB ROS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/ros/*.cpp)
list(FILTER ROS_SOURCES EXCLUDE REGEX ".*_main\\.cpp$")
if(ROS_SOURCES)
  add_library(feature_tracker_nodelet ${ROS_SOURCES})
  target_include_directories(feature_tracker_nodelet PUBLIC include ${catkin_INCLUDE_DIRS})
  target_link_libraries(feature_tracker_nodelet feature_tracker_core ${catkin_LIBRARIES})
  set_target_properties(feature_tracker_nodelet PROPERTIES INSTALL_RPATH "${FT_LIB_RPATH}")
  install(TARGETS feature_tracker_nodelet LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
endif()
file(GLOB MAIN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/ros/*_main.cpp)
foreach(src ${MAIN_SOURCES})
  get_filename_component(exe ${src} NAME_WE)
  string(REGEX REPLACE "_main$" "" exe ${exe})
  add_executable(${exe} ${src})
  target_link_libraries(${exe} feature_tracker_nodelet feature_tracker_core ${catkin_LIBRARIES})
  set_target_properties(${exe} PROPERTIES INSTALL_RPATH "${FT_BIN_RPATH}")
  install(TARGETS ${exe} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()
# Offline tools (benchmarks, data checks) that need no ROS.
file(GLOB TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/tools/*.cpp)
foreach(src ${TOOL_SOURCES})
  get_filename_component(exe ${src} NAME_WE)
  add_executable(${exe} ${src})
  target_link_libraries(${exe} feature_tracker_core)
  set_target_properties(${exe} PROPERTIES INSTALL_RPATH "${FT_BIN_RPATH}")
  install(TARGETS ${exe} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()

install(TARGETS feature_tracker_core ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY include/feature_tracker/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

# gtests: one binary per test/*_test.cpp, named <pkg>_<file>_gtest in build/<pkg>/gtest (scripts/run_tests.sh).
if(CATKIN_ENABLE_TESTING)
  find_package(GTest REQUIRED)
  file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*_test.cpp)
  foreach(src ${TEST_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    set(tgt ${PROJECT_NAME}_${name}_gtest)
    add_executable(${tgt} ${src})
    # ROS shell tests (ros_*_test) also get the nodelet library.
    target_include_directories(${tgt} PRIVATE ${catkin_INCLUDE_DIRS})
    target_link_libraries(${tgt} feature_tracker_core ${catkin_LIBRARIES} GTest::gtest GTest::gtest_main pthread)
    if(name MATCHES "^ros_" AND TARGET feature_tracker_nodelet)
      target_link_libraries(${tgt} feature_tracker_nodelet)
    endif()
    target_compile_definitions(${tgt} PRIVATE
      VINS_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../.."
      FT_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/test/data")
    set_target_properties(${tgt} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/gtest)
  endforeach()
endif()
