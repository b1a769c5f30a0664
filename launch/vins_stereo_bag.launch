<!-- VINS-Stereo on a bag: vins_stereo.launch plus rosbag play of bag:= at rate:=, and a recording of the outputs
     into output_dir/vins_output.bag. The player is required: when the bag ends, roslaunch shuts every node down
     (the estimator first processes what it has buffered and writes summary.json) and exits.
     Note: roslaunch's own exit code is 0 even when a required node died; callers that need to tell "bag ended"
     from "node died" read the "REQUIRED process [...] has died" line or output_dir/summary.json (vins-tools demo
     does, and exits non-zero naming the node). The bag is not checked here (XML comments cannot hold the
     double dash of the option): vins-tools demo runs vins_offline's check option on it before roslaunch, which
     names a missing topic or a wrong image size (README, "Bad input"). -->
<launch>
  <arg name="bag"/>
  <arg name="rate" default="1.0"/>
  <arg name="config" default="$(dirname)/../config/euroc/euroc_stereo_imu.yaml"/>
  <arg name="output_dir" default="/tmp/vins_stereo_output"/>
  <arg name="standalone" default="false"/>
  <arg name="record" default="true"/>
  <!-- seconds between advertising and the first message, so that every subscriber is connected -->
  <arg name="delay" default="3"/>
  <arg name="output" default="screen"/>
  <arg name="rviz" default="false"/>

  <include file="$(dirname)/vins_stereo.launch">
    <arg name="config" value="$(arg config)"/>
    <arg name="output_dir" value="$(arg output_dir)"/>
    <arg name="standalone" value="$(arg standalone)"/>
    <arg name="output" value="$(arg output)"/>
    <arg name="rviz" value="$(arg rviz)"/>
  </include>

  <node pkg="rosbag" type="play" name="player" required="true" output="$(arg output)"
        args="--quiet -d $(arg delay) -r $(arg rate) $(arg bag)"/>
  <!-- record_outputs.py creates output_dir before rosbag record opens its bag there (or stops the run, naming
       the folder): every node starts at once, and the estimator would create the folder too late for rosbag. -->
  <node if="$(arg record)" pkg="vins_py_tools" type="record_outputs.py" name="recorder" output="$(arg output)" required="true"
        args="$(arg output_dir) /vins_estimator/odometry /vins_estimator/imu_propagate
              /vins_estimator/path /vins_estimator/bias /vins_estimator/extrinsic /vins_estimator/timing
              /feature_tracker/timing /tf"/>
</launch>
