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
      throw;  // refused: the Loader drops this nodelet, its `nodelet load` exits 255 (docs/architecture.md)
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
