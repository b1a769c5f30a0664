<?xml version="1.0"?>
<package format="3">
  <name>vins_core</name>
  <version>0.1.0</version>
  <description>VINS-Stereo shared core (the role OpenVINS' ov_core plays): camera models and calibration, IMU types,
    strict YAML helpers, the FeatureFrame contract, dataset input (ASL folder, ROS bag), image conversion, timing,
    JSON and benchmark statistics. ROS-free library vins_core, plus vins_core_ros (feature message, bag source) for
    the ROS shells and the offline runner.</description>
  <maintainer email="dev@vins-stereo.invalid">VINS-Stereo developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>roscpp</depend>
  <depend>rosbag</depend>
  <depend>sensor_msgs</depend>
  <depend>eigen</depend>
  <depend>yaml-cpp</depend>
  <test_depend>gtest</test_depend>
</package>
