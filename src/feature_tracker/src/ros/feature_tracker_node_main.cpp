// Plain node feature_tracker_node: the same shell as the nodelet, for launches without a nodelet manager.
#include <ros/callback_queue.h>
#include <ros/ros.h>

#include <atomic>
#include <csignal>
#include <memory>

#include "tracker_ros.h"

namespace {
std::atomic<bool> g_stop{false};
void onSigint(int) { g_stop = true; }
}  // namespace

int main(int argc, char** argv) {
  // Own SIGINT handler: the skip counters are logged before ros::shutdown(), after which rosconsole is silent.
  ros::init(argc, argv, "feature_tracker", ros::init_options::NoSigintHandler);
  std::signal(SIGINT, onSigint);
  std::unique_ptr<feature_tracker::TrackerRos> shell;
  try {
    shell = std::make_unique<feature_tracker::TrackerRos>(ros::NodeHandle(), ros::NodeHandle("~"));
  } catch (const std::exception& e) {
    ROS_FATAL("feature_tracker cannot start: %s", e.what());
    return 1;
  }
  // ros::spin() on the global queue, checking the flag between waits; callbacks run as soon as they arrive.
  while (ros::ok() && !g_stop) ros::getGlobalCallbackQueue()->callAvailable(ros::WallDuration(0.1));
  shell->logSummary();
  ros::shutdown();
  return 0;
}
