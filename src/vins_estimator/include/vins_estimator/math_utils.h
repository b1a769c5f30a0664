// Small rotation helpers shared by the preintegration, the factors and the propagator.
// Quaternions are Hamilton (Eigen::Quaterniond). The 4x4 multiplication matrices below use the math order
// (w, x, y, z); quatAmbientRotJacobian() uses Eigen's memory order (x, y, z, w) as the parameter blocks do.
#pragma once

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace vins_estimator {

inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

// First-order quaternion of a small rotation vector: [1, theta / 2], normalized (eq. 23's increment).
inline Eigen::Quaterniond deltaQ(const Eigen::Vector3d& theta) {
  const Eigen::Vector3d h = 0.5 * theta;
  return Eigen::Quaterniond(1.0, h.x(), h.y(), h.z()).normalized();
}

// Exact exponential map of a rotation vector.
inline Eigen::Quaterniond expQ(const Eigen::Vector3d& theta) {
  const double a = theta.norm();
  if (a < 1e-12) return deltaQ(theta);
  return Eigen::Quaterniond(Eigen::AngleAxisd(a, theta / a));
}

// Rotation vector of a unit quaternion (inverse of expQ).
inline Eigen::Vector3d logQ(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.w() < 0.0 ? Eigen::Quaterniond(-q_in.coeffs()) : q_in;
  const double n = q.vec().norm();
  if (n < 1e-12) return 2.0 * q.vec();
  return 2.0 * std::atan2(n, q.w()) / n * q.vec();
}

// Right Jacobian of SO(3): Exp(phi + d) ~ Exp(phi) Exp(Jr(phi) d).
inline Eigen::Matrix3d rightJacobianSO3(const Eigen::Vector3d& phi) {
  const double a = phi.norm();
  const Eigen::Matrix3d K = skew(phi);
  if (a < 1e-6) return Eigen::Matrix3d::Identity() - 0.5 * K + K * K / 6.0;
  return Eigen::Matrix3d::Identity() - (1.0 - std::cos(a)) / (a * a) * K + (a - std::sin(a)) / (a * a * a) * K * K;
}

// Keep w >= 0 so the small-angle vector part is a valid error.
inline Eigen::Quaterniond positify(const Eigen::Quaterniond& q) {
  return q.w() >= 0.0 ? q : Eigen::Quaterniond(-q.w(), -q.x(), -q.y(), -q.z());
}

// [q]_L with q (x) p = [q]_L p, order (w, x, y, z).
inline Eigen::Matrix4d qLeft(const Eigen::Quaterniond& q) {
  Eigen::Matrix4d m;
  m(0, 0) = q.w();
  m.block<1, 3>(0, 1) = -q.vec().transpose();
  m.block<3, 1>(1, 0) = q.vec();
  m.block<3, 3>(1, 1) = q.w() * Eigen::Matrix3d::Identity() + skew(q.vec());
  return m;
}

// [p]_R with q (x) p = [p]_R q, order (w, x, y, z).
inline Eigen::Matrix4d qRight(const Eigen::Quaterniond& p) {
  Eigen::Matrix4d m;
  m(0, 0) = p.w();
  m.block<1, 3>(0, 1) = -p.vec().transpose();
  m.block<3, 1>(1, 0) = p.vec();
  m.block<3, 3>(1, 1) = p.w() * Eigen::Matrix3d::Identity() - skew(p.vec());
  return m;
}

// d theta / d q (3x4, columns in Eigen memory order x, y, z, w) of the body-frame rotation error
// theta = 2 vec(q_hat^-1 (x) q) at q = q_hat. The factors compute their rotation Jacobians for the right
// perturbation q = q_hat (x) Exp(theta) and multiply by this matrix to get the ambient Jacobian Ceres wants
// with EigenQuaternionManifold. Its radial column combination is zero (M q_hat = 0), so only the tangent part
// counts, whatever convention the manifold's Plus uses.
inline Eigen::Matrix<double, 3, 4> quatAmbientRotJacobian(const Eigen::Quaterniond& q) {
  Eigen::Matrix<double, 3, 4> m;
  m.leftCols<3>() = 2.0 * (q.w() * Eigen::Matrix3d::Identity() - skew(q.vec()));
  m.col(3) = -2.0 * q.vec();
  return m;
}

// Write a residual's ambient Jacobian w.r.t. one 7-dim pose block (row-major R x 7, as Ceres stores it) from
// its derivatives w.r.t. the position and the right-perturbation rotation vector.
template <int R>
inline void writePoseJacobian(double* out, const Eigen::Matrix<double, R, 3>& d_p,
                              const Eigen::Matrix<double, R, 3>& d_theta, const Eigen::Quaterniond& q) {
  Eigen::Map<Eigen::Matrix<double, R, 7, Eigen::RowMajor>> J(out);
  J.template leftCols<3>() = d_p;
  J.template rightCols<4>() = d_theta * quatAmbientRotJacobian(q);
}

// How a factor writes a pose block's Jacobian: Ceres' ambient R x 7 (writePoseJacobian), or the R x 6
// [d_p d_theta] of the right perturbation that the window solver maps to its tangent itself (right_tangent_cost.h).
enum class PoseJacobian { kAmbient, kRight };

template <int R>
inline void writePose(double* out, const Eigen::Matrix<double, R, 3>& d_p, const Eigen::Matrix<double, R, 3>& d_theta,
                      const Eigen::Quaterniond& q, PoseJacobian form) {
  if (form == PoseJacobian::kAmbient) return writePoseJacobian<R>(out, d_p, d_theta, q);
  Eigen::Map<Eigen::Matrix<double, R, 6, Eigen::RowMajor>> J(out);
  J.template leftCols<3>() = d_p;
  J.template rightCols<3>() = d_theta;
}

// Yaw-pitch-roll (Z-Y-X, radians) of a rotation matrix and back.
inline Eigen::Vector3d yawPitchRoll(const Eigen::Matrix3d& R) {
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  const double pitch = std::atan2(-R(2, 0), std::hypot(R(0, 0), R(1, 0)));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  return Eigen::Vector3d(yaw, pitch, roll);
}

inline Eigen::Matrix3d rotationFromYawPitchRoll(const Eigen::Vector3d& ypr) {
  return (Eigen::AngleAxisd(ypr.x(), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(ypr.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(ypr.z(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// R_w_c such that R_w_c * g_c is parallel to +z (paper 2.3: W g = [0 0 g]^T) with zero yaw.
inline Eigen::Matrix3d gravityAlignedRotation(const Eigen::Vector3d& g_c) {
  Eigen::Matrix3d R = Eigen::Quaterniond::FromTwoVectors(g_c.normalized(), Eigen::Vector3d::UnitZ())
                          .toRotationMatrix();
  const double yaw = yawPitchRoll(R).x();
  return rotationFromYawPitchRoll(Eigen::Vector3d(-yaw, 0.0, 0.0)) * R;
}

}  // namespace vins_estimator
