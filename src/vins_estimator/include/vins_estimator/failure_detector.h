// Failure detection after each window update (issue 5): too few tracked features, biases beyond bounds, jumps in
// position or rotation of the newest state between updates, non-finite state. Returns the cause, empty if healthy.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

#include "vins_estimator/estimator_config.h"

namespace vins_estimator {

struct FailureCheckInput {
  int tracked = 0;                  // triangulated landmarks seen in the newest frame
  bool state_finite = true;         // every window block finite
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero(), b_g = Eigen::Vector3d::Zero();  // newest frame
  bool has_previous = false;        // newest state of the previous update available
  Eigen::Vector3d p_prev = Eigen::Vector3d::Zero(), p_now = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_prev = Eigen::Quaterniond::Identity(), q_now = Eigen::Quaterniond::Identity();
};

std::string detectFailure(const FailureCheckInput& in, const EstimatorConfig& cfg);

}  // namespace vins_estimator
