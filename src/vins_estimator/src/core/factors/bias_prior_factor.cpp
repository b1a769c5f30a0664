// Bias prior of an initialization (bias_prior_factor.h): linear, so its Jacobian is constant.
#include "vins_estimator/factors/bias_prior_factor.h"

namespace vins_estimator {

bool BiasPriorFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Eigen::Map<const Eigen::Vector3d> b_a(parameters[0] + 3), b_g(parameters[0] + 6);
  Eigen::Map<Eigen::Matrix<double, 6, 1>> r(residuals);
  r.head<3>() = inv_sigma_a_ * (b_a - b_a0_);
  r.tail<3>() = inv_sigma_g_ * (b_g - b_g0_);
  if (jacobians && jacobians[0]) {
    Eigen::Map<Eigen::Matrix<double, 6, 9, Eigen::RowMajor>> J(jacobians[0]);
    J.setZero();
    J.block<3, 3>(0, 3) = inv_sigma_a_ * Eigen::Matrix3d::Identity();
    J.block<3, 3>(3, 6) = inv_sigma_g_ * Eigen::Matrix3d::Identity();
  }
  return r.allFinite();
}

void InitialBiasPrior::arm(const double* speed_bias) {
  b_a0_ = Eigen::Map<const Eigen::Vector3d>(speed_bias + 3);
  b_g0_ = Eigen::Map<const Eigen::Vector3d>(speed_bias + 6);
  armed_ = true;
}

}  // namespace vins_estimator
