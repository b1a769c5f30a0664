<?xml version="1.0"?>
<package format="3">
  <name>feature_tracker</name>
  <version>0.1.0</version>
  <description>VINS-Stereo front end (paper 2.1): Shi-Tomasi detection, IMU-predicted KLT, stereo KLT with
    rotation+disparity prediction, epipolar check, F-RANSAC. ROS-free core library plus nodelet and node.</description>
  <maintainer email="dev@vins-stereo.invalid">VINS-Stereo developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>vins_core</depend>
  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>std_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>cv_bridge</depend>
  <depend>image_transport</depend>
  <depend>eigen</depend>
  <depend>yaml-cpp</depend>
  <test_depend>gtest</test_depend>
  <test_depend>rostest</test_depend>
  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
