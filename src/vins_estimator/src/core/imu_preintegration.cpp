// IMU preintegration (eqs. 21-23) with the midpoint rule, error-state covariance and bias Jacobians.
#include "vins_estimator/imu_preintegration.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "vins_estimator/math_utils.h"

namespace vins_estimator {

namespace {
void requireFinite(const Eigen::Vector3d& v, const char* what, double dt) {
  if (!v.allFinite()) {
    std::ostringstream os;
    os << "ImuPreintegration::push: non-finite " << what << " sample (dt " << dt << " s)";
    throw std::invalid_argument(os.str());
  }
}
}  // namespace

ImuPreintegration::ImuPreintegration(const Eigen::Vector3d& acc0, const Eigen::Vector3d& gyr0,
                                     const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_g,
                                     const vins_core::ImuNoise& noise)
    : linearized_acc(acc0), linearized_gyr(gyr0), noise_(noise) {
  requireFinite(acc0, "initial accelerometer", 0.0);
  requireFinite(gyr0, "initial gyroscope", 0.0);
  reset(b_a, b_g);
}

void ImuPreintegration::reset(const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_g) {
  sum_dt = 0.0;
  delta_p.setZero();
  delta_v.setZero();
  delta_q.setIdentity();
  jacobian.setIdentity();
  covariance.setZero();
  linearized_ba = b_a;
  linearized_bg = b_g;
  acc_0_ = linearized_acc;
  gyr_0_ = linearized_gyr;
  has_gap = false;
}

void ImuPreintegration::push(double dt, const Eigen::Vector3d& acc, const Eigen::Vector3d& gyr) {
  if (!std::isfinite(dt) || dt <= 0.0) {
    std::ostringstream os;
    os << "ImuPreintegration::push: dt must be finite and positive, got " << dt << " s";
    throw std::invalid_argument(os.str());
  }
  requireFinite(acc, "accelerometer", dt);
  requireFinite(gyr, "gyroscope", dt);
  dt_buf.push_back(dt);
  acc_buf.push_back(acc);
  gyr_buf.push_back(gyr);
  integrate(dt, acc, gyr);
}

void ImuPreintegration::repropagate(const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_g) {
  reset(b_a, b_g);
  for (size_t k = 0; k < dt_buf.size(); ++k) integrate(dt_buf[k], acc_buf[k], gyr_buf[k]);
}

void ImuPreintegration::append(const ImuPreintegration& next) {
  for (size_t k = 0; k < next.dt_buf.size(); ++k) push(next.dt_buf[k], next.acc_buf[k], next.gyr_buf[k]);
  has_gap = has_gap || next.has_gap;
}

// One midpoint step of eqs. 21-23 and of the linearized error dynamics
// delta_x_{k+1} = F delta_x_k + V n (error state [alpha, beta, theta, b_a, b_g], theta a right perturbation
// of gamma), n = [n_a0, n_g0, n_a1, n_g1, w_a, w_g].
void ImuPreintegration::integrate(double dt, const Eigen::Vector3d& acc_1, const Eigen::Vector3d& gyr_1) {
  if (dt > kMaxGapSeconds) has_gap = true;
  const Eigen::Vector3d& ba = linearized_ba;
  const Eigen::Vector3d& bg = linearized_bg;

  const Eigen::Matrix3d R0 = delta_q.toRotationMatrix();
  const Eigen::Vector3d w = 0.5 * (gyr_0_ + gyr_1) - bg;
  // Eq. 23 with the exact exponential of the increment, so F below is the exact derivative of this step
  // (the bias Jacobians then predict a re-integration to second order).
  const Eigen::Quaterniond dq = expQ(w * dt);
  const Eigen::Quaterniond q1 = (delta_q * dq).normalized();
  const Eigen::Matrix3d R1 = q1.toRotationMatrix();
  const Eigen::Matrix3d dR_T = dq.toRotationMatrix().transpose();  // d theta_1 / d theta_0
  const Eigen::Matrix3d Jr = rightJacobianSO3(w * dt);
  const Eigen::Vector3d a0 = acc_0_ - ba, a1 = acc_1 - ba;
  const Eigen::Vector3d a = 0.5 * (R0 * a0 + R1 * a1);
  const Eigen::Vector3d p1 = delta_p + delta_v * dt + 0.5 * a * dt * dt;  // eq. 21
  const Eigen::Vector3d v1 = delta_v + a * dt;                            // eq. 22

  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d a0_x = skew(a0), a1_x = skew(a1);
  const double dt2 = dt * dt;
  Eigen::Matrix<double, 15, 15> F = Eigen::Matrix<double, 15, 15>::Identity();
  F.block<3, 3>(kAlpha, kBeta) = I * dt;
  F.block<3, 3>(kAlpha, kTheta) = -0.25 * R0 * a0_x * dt2 - 0.25 * R1 * a1_x * dR_T * dt2;
  F.block<3, 3>(kAlpha, kBa) = -0.25 * (R0 + R1) * dt2;
  F.block<3, 3>(kAlpha, kBg) = 0.25 * R1 * a1_x * Jr * dt2 * dt;
  F.block<3, 3>(kBeta, kTheta) = -0.5 * R0 * a0_x * dt - 0.5 * R1 * a1_x * dR_T * dt;
  F.block<3, 3>(kBeta, kBa) = -0.5 * (R0 + R1) * dt;
  F.block<3, 3>(kBeta, kBg) = 0.5 * R1 * a1_x * Jr * dt2;
  F.block<3, 3>(kTheta, kTheta) = dR_T;
  F.block<3, 3>(kTheta, kBg) = -Jr * dt;

  Eigen::Matrix<double, 15, 18> V = Eigen::Matrix<double, 15, 18>::Zero();
  V.block<3, 3>(kAlpha, 0) = 0.25 * R0 * dt2;
  V.block<3, 3>(kAlpha, 3) = -0.125 * R1 * a1_x * dt2 * dt;
  V.block<3, 3>(kAlpha, 6) = 0.25 * R1 * dt2;
  V.block<3, 3>(kAlpha, 9) = V.block<3, 3>(kAlpha, 3);
  V.block<3, 3>(kBeta, 0) = 0.5 * R0 * dt;
  V.block<3, 3>(kBeta, 3) = -0.25 * R1 * a1_x * dt2;
  V.block<3, 3>(kBeta, 6) = 0.5 * R1 * dt;
  V.block<3, 3>(kBeta, 9) = V.block<3, 3>(kBeta, 3);
  V.block<3, 3>(kTheta, 3) = 0.5 * I * dt;
  V.block<3, 3>(kTheta, 9) = 0.5 * I * dt;
  V.block<3, 3>(kBa, 12) = I * dt;
  V.block<3, 3>(kBg, 15) = I * dt;

  // Noise densities [unit/sqrt(Hz)] -> discrete variances. The midpoint rule splits one interval's white
  // noise (variance sigma^2 / dt) over two independent terms n_0, n_1 with weight 1/2 each, so each gets
  // 2 sigma^2 / dt (then beta's variance grows as sigma^2 T, as in continuous time). Random walk:
  // sigma^2 / dt times V's dt^2 gives sigma^2 dt.
  const double na2 = 2.0 * noise_.acc_n * noise_.acc_n, ng2 = 2.0 * noise_.gyr_n * noise_.gyr_n;
  Eigen::Matrix<double, 18, 1> q;
  q << Eigen::Vector3d::Constant(na2), Eigen::Vector3d::Constant(ng2), Eigen::Vector3d::Constant(na2),
      Eigen::Vector3d::Constant(ng2), Eigen::Vector3d::Constant(noise_.acc_w * noise_.acc_w),
      Eigen::Vector3d::Constant(noise_.gyr_w * noise_.gyr_w);
  q /= dt;

  jacobian = F * jacobian;
  covariance = F * covariance * F.transpose() + V * q.asDiagonal() * V.transpose();
  covariance = 0.5 * (covariance + covariance.transpose()).eval();

  delta_p = p1;
  delta_v = v1;
  delta_q = q1;
  sum_dt += dt;
  acc_0_ = acc_1;
  gyr_0_ = gyr_1;
}

Eigen::Vector3d ImuPreintegration::correctedDeltaP(const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) const {
  return delta_p + jacobian.block<3, 3>(kAlpha, kBa) * (ba - linearized_ba) +
         jacobian.block<3, 3>(kAlpha, kBg) * (bg - linearized_bg);
}

Eigen::Vector3d ImuPreintegration::correctedDeltaV(const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) const {
  return delta_v + jacobian.block<3, 3>(kBeta, kBa) * (ba - linearized_ba) +
         jacobian.block<3, 3>(kBeta, kBg) * (bg - linearized_bg);
}

Eigen::Quaterniond ImuPreintegration::correctedDeltaQ(const Eigen::Vector3d& bg) const {
  return delta_q * deltaQ(jacobian.block<3, 3>(kTheta, kBg) * (bg - linearized_bg));
}

// Eq. 20. The rotation row is 2 vec(gamma^-1 (x) q_i^-1 (x) q_j): eq. 20's term expressed in gamma's own
// frame (the frame its covariance is propagated in), as VINS-Mono does; both vanish at the same states.
Eigen::Matrix<double, 15, 1> ImuPreintegration::evaluate(const Eigen::Vector3d& p_i, const Eigen::Quaterniond& q_i,
    const Eigen::Vector3d& v_i, const Eigen::Vector3d& ba_i, const Eigen::Vector3d& bg_i,
    const Eigen::Vector3d& p_j, const Eigen::Quaterniond& q_j, const Eigen::Vector3d& v_j,
    const Eigen::Vector3d& ba_j, const Eigen::Vector3d& bg_j, const Eigen::Vector3d& g_w) const {
  const double T = sum_dt;
  const Eigen::Quaterniond qi_inv = q_i.inverse();
  Eigen::Matrix<double, 15, 1> r;
  r.segment<3>(kAlpha) = qi_inv * (0.5 * g_w * T * T + p_j - p_i - v_i * T) - correctedDeltaP(ba_i, bg_i);
  r.segment<3>(kBeta) = qi_inv * (g_w * T + v_j - v_i) - correctedDeltaV(ba_i, bg_i);
  r.segment<3>(kTheta) = 2.0 * (correctedDeltaQ(bg_i).inverse() * (qi_inv * q_j)).vec();
  r.segment<3>(kBa) = ba_j - ba_i;
  r.segment<3>(kBg) = bg_j - bg_i;
  return r;
}

Eigen::Matrix<double, 15, 15> ImuPreintegration::sqrtInformation() const {
  const Eigen::Matrix<double, 15, 15> info =
      covariance.ldlt().solve(Eigen::Matrix<double, 15, 15>::Identity());
  Eigen::LLT<Eigen::Matrix<double, 15, 15>> llt(0.5 * (info + info.transpose()));
  return llt.matrixU();
}

}  // namespace vins_estimator
