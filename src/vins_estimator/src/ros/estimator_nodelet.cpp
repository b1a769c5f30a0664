// Nodelet vins_estimator/EstimatorNodelet: the EstimatorRos shell in a nodelet manager (zero-copy features from the
// tracker nodelet).
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>

#include <memory>

#include "estimator_ros.h"
#include "vins_core/ros/callback_thread.h"

namespace vins_estimator {

class EstimatorNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    try {
      // The callbacks one at a time on a thread of this nodelet (vins_core/ros/callback_thread.h); the solve runs
      // on EstimatorRos's own thread.
      shell_ = std::make_unique<EstimatorRos>(thread_.handle(getNodeHandle()), getPrivateNodeHandle(), "nodelet");
      thread_.start();
    } catch (const std::exception& e) {
      NODELET_FATAL("vins_estimator cannot start: %s", e.what());
      ros::requestShutdown();  // ends the manager: roslaunch (required="true") stops instead of hanging
    }
  }
  std::unique_ptr<EstimatorRos> shell_;
  // Declared after the shell, so destroyed before it: its destructor joins the thread, and no callback runs while
  // the shell goes.
  vins_core::CallbackThread thread_;
};

}  // namespace vins_estimator

PLUGINLIB_EXPORT_CLASS(vins_estimator::EstimatorNodelet, nodelet::Nodelet)
