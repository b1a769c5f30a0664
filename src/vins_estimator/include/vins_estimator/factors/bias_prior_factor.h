// Prior on the IMU biases of the oldest frame while the window has no marginalization prior (right after an
// initialization). Without it the first prior made at rest cannot separate tilt from the accelerometer bias
// (R^T g + b_a is all a still IMU measures), and the attitude runs along that null space: measured 10.4 deg on
// the real static EuRoC excerpt. OpenVINS starts its filter with a bias covariance for the same reason.
#pragma once

#include <Eigen/Core>
#include <ceres/sized_cost_function.h>

namespace vins_estimator {

// r = [(b_a - b_a0) / sigma_a; (b_g - b_g0) / sigma_g] on the speed-bias block (9: v, b_a, b_g).
class BiasPriorFactor : public ceres::SizedCostFunction<6, 9> {
 public:
  BiasPriorFactor(const Eigen::Vector3d& b_a0, const Eigen::Vector3d& b_g0, double sigma_a, double sigma_g)
      : b_a0_(b_a0), b_g0_(b_g0), inv_sigma_a_(1.0 / sigma_a), inv_sigma_g_(1.0 / sigma_g) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Eigen::Vector3d b_a0_, b_g0_;
  double inv_sigma_a_, inv_sigma_g_;
};

// The initializer's belief in its biases: armed at the oldest frame's biases whenever the window has no usable
// prior (after an initialization, or a prior dropped as unusable), carried into the first prior by the
// marginalization of that frame (window_prior.h), and disarmed once a prior exists.
class InitialBiasPrior {
 public:
  InitialBiasPrior(double sigma_a, double sigma_g) : sigma_a_(sigma_a), sigma_g_(sigma_g) {}
  void arm(const double* speed_bias);
  void disarm() { armed_ = false; }
  bool armed() const { return armed_; }
  ceres::CostFunction* newFactor() const { return new BiasPriorFactor(b_a0_, b_g0_, sigma_a_, sigma_g_); }

 private:
  double sigma_a_, sigma_g_;
  bool armed_ = false;
  Eigen::Vector3d b_a0_ = Eigen::Vector3d::Zero(), b_g0_ = Eigen::Vector3d::Zero();
};

}  // namespace vins_estimator
