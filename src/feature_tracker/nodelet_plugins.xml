<library path="lib/libfeature_tracker_nodelet">
  <class name="feature_tracker/FeatureTrackerNodelet" type="feature_tracker::FeatureTrackerNodelet"
         base_class_type="nodelet::Nodelet">
    <description>VINS-Stereo front end: stereo images + IMU in, sensor_msgs/PointCloud features out.</description>
  </class>
</library>
