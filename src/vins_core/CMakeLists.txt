cmake_minimum_required(VERSION 3.10)
project(vins_core)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

find_package(catkin REQUIRED COMPONENTS roscpp rosbag sensor_msgs)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Eigen3 REQUIRED)
find_package(yaml-cpp REQUIRED)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES vins_core vins_core_ros
  CATKIN_DEPENDS roscpp rosbag sensor_msgs
  DEPENDS OpenCV)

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

# gtests: one binary per test/*_test.cpp, named vins_core_<file>_gtest in build/vins_core/gtest (scripts/run_tests.sh).
if(CATKIN_ENABLE_TESTING)
  find_package(GTest REQUIRED)
  file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*_test.cpp)
  foreach(src ${TEST_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    set(tgt ${PROJECT_NAME}_${name}_gtest)
    add_executable(${tgt} ${src})
    target_link_libraries(${tgt} vins_core_ros GTest::gtest GTest::gtest_main pthread)
    target_compile_definitions(${tgt} PRIVATE VINS_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../..")
    set_target_properties(${tgt} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/gtest)
  endforeach()
endif()
