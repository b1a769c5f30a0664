cmake_minimum_required(VERSION 3.10)
project(feature_tracker)

find_package(catkin REQUIRED COMPONENTS vins_core roscpp nodelet pluginlib std_msgs sensor_msgs geometry_msgs cv_bridge
  image_transport)
find_package(OpenCV REQUIRED COMPONENTS core imgproc video calib3d features2d highgui imgcodecs)
find_package(Eigen3 REQUIRED)
find_package(yaml-cpp REQUIRED)
vins_cxx_defaults()  # vins_core/cmake/vins_build.cmake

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
vins_add_shell_library(feature_tracker_nodelet LIBS feature_tracker_core ${catkin_LIBRARIES} RPATH "${FT_LIB_RPATH}")
vins_add_programs(GLOB ${CMAKE_CURRENT_SOURCE_DIR}/src/ros/*_main.cpp SUFFIX _main
  LIBS feature_tracker_nodelet feature_tracker_core ${catkin_LIBRARIES} RPATH "${FT_BIN_RPATH}")
# Offline tools (benchmarks, data checks) that need no ROS.
vins_add_programs(GLOB ${CMAKE_CURRENT_SOURCE_DIR}/src/tools/*.cpp LIBS feature_tracker_core RPATH "${FT_BIN_RPATH}")

install(TARGETS feature_tracker_core ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY include/feature_tracker/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

# gtests (vins_add_gtests); ROS shell tests (ros_*_test) also get the nodelet library.
vins_add_gtests(LIBS feature_tracker_core ${catkin_LIBRARIES} TARGETS FT_TESTS)
foreach(tgt ${FT_TESTS})
  target_include_directories(${tgt} PRIVATE ${catkin_INCLUDE_DIRS})
  target_compile_definitions(${tgt} PRIVATE FT_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/test/data")
  if(tgt MATCHES "_ros_" AND TARGET feature_tracker_nodelet)
    target_link_libraries(${tgt} feature_tracker_nodelet)
  endif()
endforeach()
