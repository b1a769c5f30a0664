<library path="lib/libvins_estimator_nodelet">
  <class name="vins_estimator/EstimatorNodelet" type="vins_estimator::EstimatorNodelet"
         base_class_type="nodelet::Nodelet">
    <description>VINS-Stereo back end: features + IMU in, odometry (window rate and IMU rate) out.</description>
  </class>
</library>
