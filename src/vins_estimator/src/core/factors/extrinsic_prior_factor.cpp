#include "vins_estimator/factors/extrinsic_prior_factor.h"

#include <algorithm>

#include "vins_estimator/factors/pose_manifold.h"

namespace vins_estimator {

ExtrinsicPriorFactor::ExtrinsicPriorFactor(const double* T0, double sigma_trans_m, double sigma_rot_rad) {
  std::copy(T0, T0 + 7, T0_);
  w_.head<3>().setConstant(1.0 / sigma_trans_m);
  w_.tail<3>().setConstant(2.0 / sigma_rot_rad);  // Minus' rotation part is half the angle
}

bool ExtrinsicPriorFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const PoseManifold manifold;
  Eigen::Map<Eigen::Matrix<double, 6, 1>> r(residuals);
  if (!manifold.Minus(parameters[0], T0_, residuals)) return false;
  r = r.cwiseProduct(w_);
  if (jacobians && jacobians[0]) {
    Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobians[0]);
    J = w_.asDiagonal() * poseMinusJacobian(parameters[0], T0_);
  }
  return true;
}

}  // namespace vins_estimator
