// Standstill constraints (zero-velocity update, OpenVINS' UpdaterZeroVelocity in a sliding window): while the
// body stands still the speed of a frame is zero and two consecutive frames share one pose. Weights are the IMU
// noise over the frame interval (see standstill.h). Ambient pose Jacobians as in pose_manifold.h.
#pragma once

#include <ceres/sized_cost_function.h>

namespace vins_estimator {

// r = v_k / sigma_v on the speed-bias block (9) of a still frame.
class ZeroVelocityFactor : public ceres::SizedCostFunction<3, 9> {
 public:
  explicit ZeroVelocityFactor(double sigma_v) : inv_sigma_(1.0 / sigma_v) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  double inv_sigma_;
};

// r = [(p_j - p_i) / sigma_p; 2 vec(q_i^-1 q_j) / sigma_theta] between the poses (7, 7) of consecutive still frames.
class ZeroMotionFactor : public ceres::SizedCostFunction<6, 7, 7> {
 public:
  ZeroMotionFactor(double sigma_p, double sigma_theta) : inv_sigma_p_(1.0 / sigma_p), inv_sigma_th_(1.0 / sigma_theta) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  double inv_sigma_p_, inv_sigma_th_;
};

}  // namespace vins_estimator
