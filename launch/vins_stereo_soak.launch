<!-- Soak run of `vins-tools soak`: vins_stereo.launch fed by soak_player.py, which plays the soak_loop render
     (asl:=) in real time for minutes:= and measures the odometry latency. The player is required: when its time
     is played, roslaunch shuts every node down (the estimator writes its outputs) and exits. -->
<launch>
  <arg name="asl"/>
  <arg name="minutes" default="30"/>
  <arg name="loop_start" default="10"/>
  <arg name="period" default="20"/>
  <arg name="config" default="$(dirname)/../config/euroc/euroc_stereo_imu.yaml"/>
  <arg name="output_dir" default="/tmp/vins_stereo_soak"/>
  <arg name="standalone" default="false"/>
  <arg name="output" default="screen"/>

  <include file="$(dirname)/vins_stereo.launch">
    <arg name="config" value="$(arg config)"/>
    <arg name="output_dir" value="$(arg output_dir)"/>
    <arg name="standalone" value="$(arg standalone)"/>
    <arg name="output" value="$(arg output)"/>
  </include>

  <node pkg="vins_py_tools" type="soak_player.py" name="player" required="true" output="$(arg output)"
        args="--asl $(arg asl) --out $(arg output_dir)/soak --minutes $(arg minutes)
              --loop-start $(arg loop_start) --period $(arg period)"/>
</launch>
