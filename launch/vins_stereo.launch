<!-- VINS-Stereo on live topics (/cam0/image_raw, /cam1/image_raw, /imu0 by default; the topics come from the
     config). One nodelet manager with the tracker and estimator nodelets (zero-copy), or two plain nodes with
     standalone:=true. Every process is required: if one dies, roslaunch shuts the others down. -->
<launch>
  <arg name="config" default="$(dirname)/../config/euroc/euroc_stereo_imu.yaml"/>
  <!-- run outputs (trajectory.tum, imu_propagate.tum, timing CSVs, logs); "" = output_path of the config -->
  <arg name="output_dir" default=""/>
  <arg name="standalone" default="false"/>
  <arg name="manager" default="vins_manager"/>
  <arg name="output" default="screen"/>
  <!-- rviz:=true shows odometry, path and tracked features with config/vins_stereo.rviz (Debian package rviz) -->
  <arg name="rviz" default="false"/>

  <group unless="$(arg standalone)">
    <node pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="$(arg output)"
          required="true">
      <param name="num_worker_threads" value="4"/>
    </node>
    <!-- Both loaded without a bond (the no-bond option): each load process unloads its nodelet on Ctrl-C, and
         roslaunch sees the manager die itself. Open bonds crashed the manager's destructor when a launch was
         stopped while the nodelets were loading (docs/architecture.md, "Packages and the include graph"). -->
    <node pkg="nodelet" type="nodelet" name="feature_tracker" output="$(arg output)" required="true"
          args="load feature_tracker/FeatureTrackerNodelet $(arg manager) --no-bond">
      <param name="config_file" value="$(arg config)"/>
    </node>
    <node pkg="nodelet" type="nodelet" name="vins_estimator" output="$(arg output)" required="true"
          args="load vins_estimator/EstimatorNodelet $(arg manager) --no-bond">
      <param name="config_file" value="$(arg config)"/>
      <param name="output_dir" value="$(arg output_dir)"/>
    </node>
  </group>

  <group if="$(arg standalone)">
    <node pkg="feature_tracker" type="feature_tracker_node" name="feature_tracker" output="$(arg output)"
          required="true">
      <param name="config_file" value="$(arg config)"/>
    </node>
    <node pkg="vins_estimator" type="vins_estimator_node" name="vins_estimator" output="$(arg output)"
          required="true">
      <param name="config_file" value="$(arg config)"/>
      <param name="output_dir" value="$(arg output_dir)"/>
    </node>
  </group>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(dirname)/../config/vins_stereo.rviz"/>
</launch>
