// Nodelet feature_tracker/FeatureTrackerNodelet: the TrackerRos shell in a nodelet manager (zero-copy to the
// estimator nodelet).
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>

#include <memory>

#include "tracker_ros.h"

namespace feature_tracker {

class FeatureTrackerNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    try {
      // getNodeHandle (not the MT one): this nodelet's callbacks run one at a time.
      shell_ = std::make_unique<TrackerRos>(getNodeHandle(), getPrivateNodeHandle());
    } catch (const std::exception& e) {
      // A nodelet cannot exit the manager's process by itself; shutting ROS down ends the manager with the error
      // logged, and roslaunch (required="true") stops the launch instead of hanging.
      NODELET_FATAL("feature_tracker cannot start: %s", e.what());
      ros::requestShutdown();
    }
  }
  std::unique_ptr<TrackerRos> shell_;
};

}  // namespace feature_tracker

PLUGINLIB_EXPORT_CLASS(feature_tracker::FeatureTrackerNodelet, nodelet::Nodelet)
