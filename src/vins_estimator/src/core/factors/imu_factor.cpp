// IMU factor (eq. 20) with analytic Jacobians (right perturbations mapped to ambient, see pose_manifold.h).
#include "vins_estimator/factors/imu_factor.h"

#include "vins_estimator/math_utils.h"

namespace vins_estimator {

ImuFactor::ImuFactor(const ImuPreintegration* pre, const Eigen::Vector3d& g_w)
    : pre_(pre), g_w_(g_w), sqrt_info_(pre->sqrtInformation()) {}

namespace {
// d vec(conj(f(phi))) / d phi for f(phi) = normalize([1, phi / 2]) (math_utils deltaQ), in (w, x, y, z).
Eigen::Matrix<double, 4, 3> dConjDeltaQ(const Eigen::Vector3d& phi) {
  Eigen::Vector4d u(1.0, 0.5 * phi.x(), 0.5 * phi.y(), 0.5 * phi.z());
  const double s = u.norm();
  const Eigen::Vector4d f = u / s;
  Eigen::Matrix<double, 4, 3> du = Eigen::Matrix<double, 4, 3>::Zero();
  du.bottomRows<3>() = 0.5 * Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 4, 3> df = (Eigen::Matrix4d::Identity() - f * f.transpose()) / s * du;
  df.bottomRows<3>() *= -1.0;  // conjugate
  return df;
}
}  // namespace

bool ImuFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Eigen::Map<const Eigen::Vector3d> Pi(parameters[0]);
  const Eigen::Map<const Eigen::Quaterniond> Qi(parameters[0] + 3);
  const Eigen::Map<const Eigen::Vector3d> Vi(parameters[1]), Bai(parameters[1] + 3), Bgi(parameters[1] + 6);
  const Eigen::Map<const Eigen::Vector3d> Pj(parameters[2]);
  const Eigen::Map<const Eigen::Quaterniond> Qj(parameters[2] + 3);
  const Eigen::Map<const Eigen::Vector3d> Vj(parameters[3]), Baj(parameters[3] + 3), Bgj(parameters[3] + 6);

  Eigen::Map<Eigen::Matrix<double, 15, 1>> r(residuals);
  r = pre_->evaluate(Pi, Qi, Vi, Bai, Bgi, Pj, Qj, Vj, Baj, Bgj, g_w_);
  const Eigen::Matrix<double, 15, 15>& sqrt_info = sqrt_info_;
  r = sqrt_info * r;
  if (!jacobians) return r.allFinite();

  const double T = pre_->sum_dt;
  const Eigen::Matrix<double, 15, 15>& J = pre_->jacobian;
  const Eigen::Matrix3d dp_dba = J.block<3, 3>(kAlpha, kBa), dp_dbg = J.block<3, 3>(kAlpha, kBg);
  const Eigen::Matrix3d dv_dba = J.block<3, 3>(kBeta, kBa), dv_dbg = J.block<3, 3>(kBeta, kBg);
  const Eigen::Matrix3d dq_dbg = J.block<3, 3>(kTheta, kBg);
  const Eigen::Matrix3d RiT = Qi.toRotationMatrix().transpose();
  const Eigen::Quaterniond c = pre_->correctedDeltaQ(Bgi);
  const Eigen::Quaterniond qij = Qi.conjugate() * Qj;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();

  if (jacobians[0]) {  // pose_i
    Eigen::Matrix<double, 15, 3> d_p = Eigen::Matrix<double, 15, 3>::Zero(), d_th = d_p;
    d_p.block<3, 3>(kAlpha, 0) = -RiT;
    d_th.block<3, 3>(kAlpha, 0) = skew(RiT * (0.5 * g_w_ * T * T + Pj - Pi - Vi * T));
    // r_theta = 2 vec(c^-1 (x) [1, -dth/2] (x) q_ij)
    d_th.block<3, 3>(kTheta, 0) = -(qLeft(c.conjugate()) * qRight(qij)).bottomRightCorner<3, 3>();
    d_th.block<3, 3>(kBeta, 0) = skew(RiT * (g_w_ * T + Vj - Vi));
    writePoseJacobian<15>(jacobians[0], sqrt_info * d_p, sqrt_info * d_th, Qi);
  }
  if (jacobians[1]) {  // speed_bias_i
    Eigen::Map<Eigen::Matrix<double, 15, 9, Eigen::RowMajor>> Jsb(jacobians[1]);
    Eigen::Matrix<double, 15, 9> d = Eigen::Matrix<double, 15, 9>::Zero();
    d.block<3, 3>(kAlpha, 0) = -RiT * T;
    d.block<3, 3>(kAlpha, 3) = -dp_dba;
    d.block<3, 3>(kAlpha, 6) = -dp_dbg;
    // r_theta = 2 vec([gamma^-1 q_ij]_R conj(f(phi))), phi = dq_dbg (bg_i - linearized_bg)
    const Eigen::Vector3d phi = dq_dbg * (Bgi - pre_->linearized_bg);
    const Eigen::Quaterniond e = pre_->delta_q.conjugate() * qij;
    d.block<3, 3>(kTheta, 6) = 2.0 * (qRight(e) * dConjDeltaQ(phi)).bottomRows<3>() * dq_dbg;
    d.block<3, 3>(kBeta, 0) = -RiT;
    d.block<3, 3>(kBeta, 3) = -dv_dba;
    d.block<3, 3>(kBeta, 6) = -dv_dbg;
    d.block<3, 3>(kBa, 3) = -I;
    d.block<3, 3>(kBg, 6) = -I;
    Jsb = sqrt_info * d;
  }
  if (jacobians[2]) {  // pose_j
    Eigen::Matrix<double, 15, 3> d_p = Eigen::Matrix<double, 15, 3>::Zero(), d_th = d_p;
    d_p.block<3, 3>(kAlpha, 0) = RiT;
    d_th.block<3, 3>(kTheta, 0) = qLeft(c.conjugate() * qij).bottomRightCorner<3, 3>();
    writePoseJacobian<15>(jacobians[2], sqrt_info * d_p, sqrt_info * d_th, Qj);
  }
  if (jacobians[3]) {  // speed_bias_j
    Eigen::Map<Eigen::Matrix<double, 15, 9, Eigen::RowMajor>> Jsb(jacobians[3]);
    Eigen::Matrix<double, 15, 9> d = Eigen::Matrix<double, 15, 9>::Zero();
    d.block<3, 3>(kBeta, 0) = RiT;
    d.block<3, 3>(kBa, 3) = I;
    d.block<3, 3>(kBg, 6) = I;
    Jsb = sqrt_info * d;
  }
  return r.allFinite();
}

}  // namespace vins_estimator
