// Nodelet feature_tracker/FeatureTrackerNodelet: the TrackerRos shell in a nodelet manager (zero-copy to the
// estimator nodelet).
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>

#include <memory>

#include "tracker_ros.h"
#include "vins_core/ros/callback_thread.h"

namespace feature_tracker {

class FeatureTrackerNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    try {
      // This nodelet's callbacks run one at a time, on its own thread (vins_core/ros/callback_thread.h).
      shell_ = std::make_unique<TrackerRos>(thread_.handle(getNodeHandle()), getPrivateNodeHandle());
      thread_.start();
    } catch (const std::exception& e) {
      NODELET_FATAL("feature_tracker cannot start: %s", e.what());
      // Refused, not shut down: the manager's Loader drops a nodelet whose onInit throws, so no bond is made to
      // its `nodelet load` process, which exits non-zero (required="true" then ends the launch); the manager,
      // perhaps shared with other nodelets, keeps running. ros::requestShutdown here used to race roslaunch: a
      // bond made for a loader already killed broke while the manager shut down, and nodelet's ~Loader ran its
      // pending unload on a destroyed mutex (boost::lock_error, ros/nodelet_core#99).
      throw;
    }
  }
  // Declared before the shell, so destroyed after it: the shell's subscriptions hand messages to its queue until
  // they are gone (a queue destroyed first crashed the manager at shutdown: boost::lock_error). Stopped first.
  vins_core::CallbackThread thread_;
  std::unique_ptr<TrackerRos> shell_;

 public:
  ~FeatureTrackerNodelet() override { thread_.stop(); }  // no callback runs while the shell goes
};

}  // namespace feature_tracker

PLUGINLIB_EXPORT_CLASS(feature_tracker::FeatureTrackerNodelet, nodelet::Nodelet)
