cmake_minimum_required(VERSION 3.10)
project(vins_core)
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/vins_build.cmake)
vins_cxx_defaults()

find_package(catkin REQUIRED COMPONENTS roscpp rosbag sensor_msgs)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Eigen3 REQUIRED)
find_package(yaml-cpp REQUIRED)

# CFG_EXTRAS: every package that finds vins_core gets the macros of cmake/vins_build.cmake.
catkin_package(
  INCLUDE_DIRS include
  LIBRARIES vins_core vins_core_ros
  CATKIN_DEPENDS roscpp rosbag sensor_msgs
  DEPENDS OpenCV
  CFG_EXTRAS vins_arch.cmake vins_build.cmake)

# ROS-free core: calibration and camera models, YAML helpers, IMU types, FeatureFrame, ASL reader, image conversion.
file(GLOB CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(vins_core ${CORE_SOURCES})
target_include_directories(vins_core PUBLIC include ${EIGEN3_INCLUDE_DIR} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(vins_core PUBLIC ${OpenCV_LIBS} yaml-cpp)

# ROS side: the feature message (header-only), image messages and the bag source.
file(GLOB ROS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/ros/*.cpp)
add_library(vins_core_ros ${ROS_SOURCES})
target_include_directories(vins_core_ros PUBLIC include ${catkin_INCLUDE_DIRS})
target_link_libraries(vins_core_ros PUBLIC vins_core ${catkin_LIBRARIES})

install(TARGETS vins_core vins_core_ros ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY include/vins_core/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})

vins_add_gtests(LIBS vins_core_ros)
