// IMU residual of eq. 20 between window frames i and j, weighted by the upper Cholesky factor of the
// inverse preintegrated covariance. Parameter blocks: pose_i (7), speed_bias_i (9), pose_j (7),
// speed_bias_j (9); residual order alpha, beta, theta, b_a, b_g. Ambient Jacobians: see pose_manifold.h.
#pragma once

#include <ceres/sized_cost_function.h>

#include "vins_estimator/imu_preintegration.h"

namespace vins_estimator {

class ImuFactor : public ceres::SizedCostFunction<15, 7, 9, 7, 9> {
 public:
  // Does not own `pre`; it must outlive the factor. The weight (sqrt information) is taken from `pre` here, once:
  // build a new factor after `pre` changes (the estimator builds its factors for every solve, after any
  // repropagation, and may repropagate between solves).
  ImuFactor(const ImuPreintegration* pre, const Eigen::Vector3d& g_w);
  static ceres::CostFunction* Create(const ImuPreintegration* pre, const Eigen::Vector3d& g_w) {
    return new ImuFactor(pre, g_w);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  const ImuPreintegration* pre_;
  Eigen::Vector3d g_w_;
  Eigen::Matrix<double, 15, 15> sqrt_info_;  // of pre_'s covariance at construction
};

}  // namespace vins_estimator
