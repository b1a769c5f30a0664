<?xml version="1.0"?>
<package format="3">
  <name>vins_py_tools</name>
  <version>0.1.0</version>
  <description>VINS-Stereo Python tools and ROS helper nodes (rostest checkers, CPU sampler).</description>
  <maintainer email="dev@vins-stereo.invalid">VINS-Stereo developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rostest</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
</package>
