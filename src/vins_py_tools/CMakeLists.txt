cmake_minimum_required(VERSION 3.10)
project(vins_py_tools)
# Catkin shell only: the Python library itself is installed into the tools venv by scripts/setup.sh
# (it needs numpy/evo versions that must not mix with Debian's ROS Python). The ROS nodes below run
# under Debian's /usr/bin/python3 and import only rospy and the standard library.
find_package(catkin REQUIRED)
catkin_package()
file(GLOB NODE_SCRIPTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/nodes/*.py)
if(NODE_SCRIPTS)
  catkin_install_python(PROGRAMS ${NODE_SCRIPTS} DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endif()
