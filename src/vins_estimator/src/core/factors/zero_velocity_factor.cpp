// Zero-velocity and zero-motion residuals of a standstill, analytic Jacobians (right perturbations mapped to the
// ambient quaternion coordinates, pose_manifold.h).
#include "vins_estimator/factors/zero_velocity_factor.h"

#include <Eigen/Geometry>

#include "vins_estimator/math_utils.h"

namespace vins_estimator {

bool ZeroVelocityFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Eigen::Map<const Eigen::Vector3d> v(parameters[0]);
  Eigen::Map<Eigen::Vector3d> r(residuals);
  r = inv_sigma_ * v;
  if (jacobians && jacobians[0]) {
    Eigen::Map<Eigen::Matrix<double, 3, 9, Eigen::RowMajor>> J(jacobians[0]);
    J.setZero();
    J.leftCols<3>() = inv_sigma_ * Eigen::Matrix3d::Identity();
  }
  return r.allFinite();
}

bool ZeroMotionFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Eigen::Map<const Eigen::Vector3d> Pi(parameters[0]), Pj(parameters[1]);
  const Eigen::Map<const Eigen::Quaterniond> Qi(parameters[0] + 3), Qj(parameters[1] + 3);
  const Eigen::Quaterniond qij = Qi.conjugate() * Qj;
  Eigen::Map<Eigen::Matrix<double, 6, 1>> r(residuals);
  r.head<3>() = inv_sigma_p_ * (Pj - Pi);
  r.tail<3>() = inv_sigma_th_ * 2.0 * qij.vec();
  if (!jacobians) return r.allFinite();
  Eigen::Matrix<double, 6, 3> d_p = Eigen::Matrix<double, 6, 3>::Zero(), d_th = d_p;
  if (jacobians[0]) {  // q_i (x) Exp(d): 2 vec([1, -d/2] (x) q_ij) -> -[q_ij]_R lower block
    d_p.topRows<3>() = -inv_sigma_p_ * Eigen::Matrix3d::Identity();
    d_th.bottomRows<3>() = -inv_sigma_th_ * qRight(qij).bottomRightCorner<3, 3>();
    writePoseJacobian<6>(jacobians[0], d_p, d_th, Qi);
  }
  if (jacobians[1]) {  // q_j (x) Exp(d): 2 vec(q_ij (x) [1, d/2]) -> [q_ij]_L lower block
    d_p.topRows<3>() = inv_sigma_p_ * Eigen::Matrix3d::Identity();
    d_th.bottomRows<3>() = inv_sigma_th_ * qLeft(qij).bottomRightCorner<3, 3>();
    writePoseJacobian<6>(jacobians[1], d_p, d_th, Qj);
  }
  return r.allFinite();
}

}  // namespace vins_estimator
