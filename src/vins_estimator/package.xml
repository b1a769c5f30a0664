<?xml version="1.0"?>
<package format="3">
  <name>vins_estimator</name>
  <version>0.1.0</version>
  <description>VINS-Stereo back end (paper 2.2, 2.3, 3.1): IMU preintegration, sliding-window stereo-inertial
    bundle adjustment on Ceres, marginalization, stereo initialization, IMU-rate propagation.</description>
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
  <depend>nav_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>tf</depend>
  <depend>eigen</depend>
  <depend>libceres-dev</depend>
  <test_depend>gtest</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rospy</test_depend>
  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
