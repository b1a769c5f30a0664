cmake_minimum_required(VERSION 3.10)
project(vins_offline)
# The installed program finds the libraries of the other colcon prefixes through its link path: no LD_LIBRARY_PATH.
set(CMAKE_INSTALL_RPATH_USE_LINK_PATH TRUE)

find_package(catkin REQUIRED COMPONENTS vins_core feature_tracker vins_estimator)
find_package(Ceres REQUIRED)   # the estimator's headers
find_package(Eigen3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
vins_cxx_defaults()  # vins_core/cmake/vins_build.cmake
catkin_package()

add_executable(vins_offline src/vins_offline.cpp)
target_include_directories(vins_offline PRIVATE ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIR} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(vins_offline ${catkin_LIBRARIES} Ceres::ceres ${OpenCV_LIBS})
install(TARGETS vins_offline RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
