#include "vins_estimator/imu_covariance.h"

#include "vins_estimator/math_utils.h"

namespace vins_estimator {

void propagateImuCovariance(StateCovariance* cov, const Eigen::Matrix3d& R0, const Eigen::Matrix3d& R1,
                            const Eigen::Vector3d& f0, const Eigen::Vector3d& f1, double dt,
                            const vins_core::ImuNoise& noise) {
  using S = StateCovariance;
  using Mat15 = Eigen::Matrix<double, S::kDim, S::kDim>;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d Rm = 0.5 * (R0 + R1);
  // World-frame specific force of the midpoint rule; Exp(theta) R f ~ R f - [R f]x theta.
  const Eigen::Matrix3d Sf = skew(0.5 * (R0 * f0 + R1 * f1));
  Mat15 F = Mat15::Identity();
  F.block<3, 3>(S::kP, S::kTheta) = -0.5 * Sf * dt * dt;
  F.block<3, 3>(S::kP, S::kV) = I * dt;
  F.block<3, 3>(S::kP, S::kBa) = -0.5 * Rm * dt * dt;
  F.block<3, 3>(S::kTheta, S::kBg) = -Rm * dt;  // R_est = R Exp((w - b_g) dt): a gyro bias error turns in world
  F.block<3, 3>(S::kV, S::kTheta) = -Sf * dt;
  F.block<3, 3>(S::kV, S::kBa) = -Rm * dt;
  // G Q G^T: the white noises enter rotated into the world frame, isotropic, so R sigma^2 I R^T = sigma^2 I.
  Mat15 Q = Mat15::Zero();
  const double na = noise.acc_n * noise.acc_n * dt, ng = noise.gyr_n * noise.gyr_n * dt;
  Q.block<3, 3>(S::kP, S::kP) = 0.25 * na * dt * dt * I;
  Q.block<3, 3>(S::kP, S::kV) = Q.block<3, 3>(S::kV, S::kP) = 0.5 * na * dt * I;
  Q.block<3, 3>(S::kV, S::kV) = na * I;
  Q.block<3, 3>(S::kTheta, S::kTheta) = ng * I;
  Q.block<3, 3>(S::kBa, S::kBa) = noise.acc_w * noise.acc_w * dt * I;
  Q.block<3, 3>(S::kBg, S::kBg) = noise.gyr_w * noise.gyr_w * dt * I;
  cov->P = F * cov->P * F.transpose() + Q;
  cov->P = 0.5 * (cov->P + cov->P.transpose());
}

}  // namespace vins_estimator
