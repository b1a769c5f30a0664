// Plain node feature_tracker_node: the same shell as the nodelet, for launches without a nodelet manager.
#include <ros/ros.h>

#include <memory>

#include "tracker_ros.h"

int main(int argc, char** argv) {
  ros::init(argc, argv, "feature_tracker");
  std::unique_ptr<feature_tracker::TrackerRos> shell;
  try {
    shell = std::make_unique<feature_tracker::TrackerRos>(ros::NodeHandle(), ros::NodeHandle("~"));
  } catch (const std::exception& e) {
    ROS_FATAL("feature_tracker cannot start: %s", e.what());
    return 1;
  }
  ros::spin();
  return 0;
}
