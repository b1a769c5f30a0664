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
      throw;  // refused: the Loader drops this nodelet, its `nodelet load` exits 255 (docs/architecture.md)
    }
  }
  // Declared before the shell, so destroyed after it: the shell's subscriptions hand messages to its queue until
  // they are gone (a queue destroyed first crashed the manager at shutdown: boost::lock_error). Stopped first.
  vins_core::CallbackThread thread_;
  std::unique_ptr<EstimatorRos> shell_;

 public:
  ~EstimatorNodelet() override { thread_.stop(); }  // no callback runs while the shell goes
};

}  // namespace vins_estimator

PLUGINLIB_EXPORT_CLASS(vins_estimator::EstimatorNodelet, nodelet::Nodelet)
