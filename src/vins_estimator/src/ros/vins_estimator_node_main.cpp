// Plain node vins_estimator_node: the same shell as the nodelet, for launches without a nodelet manager.
#include <ros/ros.h>

#include <memory>

#include "estimator_ros.h"

int main(int argc, char** argv) {
  ros::init(argc, argv, "vins_estimator");
  std::unique_ptr<vins_estimator::EstimatorRos> shell;
  try {
    shell = std::make_unique<vins_estimator::EstimatorRos>(ros::NodeHandle(), ros::NodeHandle("~"), "node");
  } catch (const std::exception& e) {
    ROS_FATAL("vins_estimator cannot start: %s", e.what());
    return 1;
  }
  ros::spin();
  shell.reset();  // joins the processing thread and writes summary.json before ROS goes away
  return 0;
}
