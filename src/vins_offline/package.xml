<?xml version="1.0"?>
<package format="3">
  <name>vins_offline</name>
  <version>0.1.0</version>
  <description>VINS-Stereo offline runner: the front end (feature_tracker) and the back end (vins_estimator) in one
    thread on an ASL folder or a bag, with no roscore, deterministic. The one package that depends on both.</description>
  <maintainer email="dev@vins-stereo.invalid">VINS-Stereo developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>vins_core</depend>
  <depend>feature_tracker</depend>
  <depend>vins_estimator</depend>
</package>
