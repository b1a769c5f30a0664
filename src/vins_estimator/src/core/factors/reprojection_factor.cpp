// Visual factors of eqs. 24-27 with analytic Jacobians (right perturbations mapped to ambient, see
// pose_manifold.h).
#include "vins_estimator/factors/reprojection_factor.h"

#include <Eigen/Geometry>

#include "vins_estimator/factors/reprojection_core.h"
#include "vins_estimator/math_utils.h"

namespace vins_estimator {

namespace {
using Pose = RigidPose;

// Eq. 24: residual on the normalized plane and d residual / d point in the target camera.
bool project(const Eigen::Vector3d& pc, const Eigen::Vector3d& obs, double sqrt_info, double* residuals,
             Eigen::Matrix<double, 2, 3>& reduce) {
  const double z = pc.z();
  Eigen::Map<Eigen::Vector2d> r(residuals);
  r = sqrt_info * (pc.head<2>() / z - obs.head<2>());
  reduce << 1.0 / z, 0.0, -pc.x() / (z * z), 0.0, 1.0 / z, -pc.y() / (z * z);
  reduce *= sqrt_info;
  return r.allFinite();
}
}  // namespace

MonoReprojectionFactor::MonoReprojectionFactor(const Eigen::Vector3d& pts_i_norm, const Eigen::Vector3d& pts_j_norm,
                                               double sqrt_info)
    : pts_i_(pts_i_norm), pts_j_(pts_j_norm), sqrt_info_(sqrt_info) {}

namespace reprojection_core {
bool mono(const Pose& Ti, const Pose& Tj, const Pose& Tbc, double lambda, const Eigen::Vector3d& pts_i,
          const Eigen::Vector3d& pts_j, double sqrt_info, double* residuals, double* const* jacobians,
          Eigen::Matrix<double, 2, 3>* d_anchor, PoseJacobian form) {
  const Eigen::Vector3d pc_i = pts_i / lambda;
  const Eigen::Vector3d pb_i = Tbc.R * pc_i + Tbc.p;
  const Eigen::Vector3d pw = Ti.R * pb_i + Ti.p;
  const Eigen::Vector3d pb_j = Tj.R.transpose() * (pw - Tj.p);
  const Eigen::Vector3d pc_j = Tbc.R.transpose() * (pb_j - Tbc.p);
  Eigen::Matrix<double, 2, 3> reduce;
  const bool ok = project(pc_j, pts_j, sqrt_info, residuals, reduce);
  if (!jacobians) return ok;

  const Eigen::Matrix3d Rcj_w = Tbc.R.transpose() * Tj.R.transpose();  // world -> camera j
  const Eigen::Matrix3d Rcj_bi = Rcj_w * Ti.R;                          // body i -> camera j
  if (jacobians[0]) {
    writePose<2>(jacobians[0], reduce * Rcj_w, reduce * Rcj_bi * -skew(pb_i), Ti.q, form);
  }
  if (jacobians[1]) {
    writePose<2>(jacobians[1], reduce * -Rcj_w, reduce * Tbc.R.transpose() * skew(pb_j), Tj.q, form);
  }
  if (jacobians[2]) {  // the extrinsic enters at both ends
    const Eigen::Matrix3d d_t = Rcj_bi - Tbc.R.transpose();
    const Eigen::Matrix3d d_th = Rcj_bi * Tbc.R * -skew(pc_i) + skew(pc_j);
    writePose<2>(jacobians[2], reduce * d_t, reduce * d_th, Tbc.q, form);
  }
  const Eigen::Matrix<double, 2, 3> d_pc_i = reduce * Rcj_bi * Tbc.R;
  if (jacobians[3]) Eigen::Map<Eigen::Vector2d>{jacobians[3]} = d_pc_i * (-pts_i / (lambda * lambda));
  if (d_anchor) *d_anchor = d_pc_i;
  return ok;
}
}  // namespace reprojection_core

bool MonoReprojectionFactor::Evaluate(double const* const* parameters, double* residuals,
                                      double** jacobians) const {
  return reprojection_core::mono(Pose(parameters[0]), Pose(parameters[1]), Pose(parameters[2]), parameters[3][0],
                                 pts_i_, pts_j_, sqrt_info_, residuals, jacobians);
}

bool MonoReprojectionFactor::evaluateRight(const RigidPose* const* poses, double const* const* parameters,
                                           double* residuals, double** jacobians) const {
  return reprojection_core::mono(*poses[0], *poses[1], *poses[2], parameters[3][0], pts_i_, pts_j_, sqrt_info_,
                                 residuals, jacobians, nullptr, PoseJacobian::kRight);
}

bool MonoFixedExtFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  return evaluate(Pose(parameters[0]), Pose(parameters[1]), parameters[2][0], residuals, jacobians,
                  PoseJacobian::kAmbient);
}

bool MonoFixedExtFactor::evaluateRight(const RigidPose* const* poses, double const* const* parameters,
                                       double* residuals, double** jacobians) const {
  return evaluate(*poses[0], *poses[1], parameters[2][0], residuals, jacobians, PoseJacobian::kRight);
}

bool MonoFixedExtFactor::evaluate(const RigidPose& Ti, const RigidPose& Tj, double lambda, double* residuals,
                                  double** jacobians, PoseJacobian form) const {
  double* J[4] = {jacobians ? jacobians[0] : nullptr, jacobians ? jacobians[1] : nullptr, nullptr,
                  jacobians ? jacobians[2] : nullptr};
  return reprojection_core::mono(Ti, Tj, ext_->cam[0], lambda, pts_i_, pts_j_, sqrt_info_, residuals,
                                 jacobians ? J : nullptr, nullptr, form);
}

StereoReprojectionFactor::StereoReprojectionFactor(const Eigen::Vector3d& pts_i_norm,
                                                   const Eigen::Vector3d& pts_j_norm, double sqrt_info)
    : pts_i_(pts_i_norm), pts_j_(pts_j_norm), sqrt_info_(sqrt_info) {}

bool StereoReprojectionFactor::Evaluate(double const* const* parameters, double* residuals,
                                        double** jacobians) const {
  const Pose Ti(parameters[0]), Tj(parameters[1]), Tbl(parameters[2]), Tbr(parameters[3]);
  const double lambda = parameters[4][0];
  // Eq. 27.
  const Eigen::Vector3d pc_i = pts_i_ / lambda;
  const Eigen::Vector3d pb_i = Tbl.R * pc_i + Tbl.p;
  const Eigen::Vector3d pw = Ti.R * pb_i + Ti.p;
  const Eigen::Vector3d pb_j = Tj.R.transpose() * (pw - Tj.p);
  const Eigen::Vector3d pc_j = Tbr.R.transpose() * (pb_j - Tbr.p);
  Eigen::Matrix<double, 2, 3> reduce;
  const bool ok = project(pc_j, pts_j_, sqrt_info_, residuals, reduce);
  if (!jacobians) return ok;

  const Eigen::Matrix3d Rcj_w = Tbr.R.transpose() * Tj.R.transpose();
  const Eigen::Matrix3d Rcj_bi = Rcj_w * Ti.R;
  if (jacobians[0]) {
    writePoseJacobian<2>(jacobians[0], reduce * Rcj_w, reduce * Rcj_bi * -skew(pb_i), Ti.q);
  }
  if (jacobians[1]) {
    writePoseJacobian<2>(jacobians[1], reduce * -Rcj_w, reduce * Tbr.R.transpose() * skew(pb_j), Tj.q);
  }
  if (jacobians[2]) {
    writePoseJacobian<2>(jacobians[2], reduce * Rcj_bi, reduce * Rcj_bi * Tbl.R * -skew(pc_i), Tbl.q);
  }
  if (jacobians[3]) {
    writePoseJacobian<2>(jacobians[3], reduce * -Tbr.R.transpose(), reduce * skew(pc_j), Tbr.q);
  }
  if (jacobians[4]) {
    Eigen::Map<Eigen::Vector2d> d_lambda(jacobians[4]);
    d_lambda = reduce * Rcj_bi * Tbl.R * (-pts_i_ / (lambda * lambda));
  }
  return ok;
}

StereoSameFrameFactor::StereoSameFrameFactor(const Eigen::Vector3d& pts_i_norm, const Eigen::Vector3d& pts_j_norm,
                                             double sqrt_info)
    : pts_i_(pts_i_norm), pts_j_(pts_j_norm), sqrt_info_(sqrt_info) {}

namespace reprojection_core {
bool sameFrame(const Pose& Tbl, const Pose& Tbr, double lambda, const Eigen::Vector3d& pts_i,
               const Eigen::Vector3d& pts_j, double sqrt_info, double* residuals, double* const* jacobians,
               Eigen::Matrix<double, 2, 3>* d_anchor, PoseJacobian form) {
  // Eq. 27 with B_i == B_j: the body pose cancels.
  const Eigen::Vector3d pc_i = pts_i / lambda;
  const Eigen::Vector3d pb = Tbl.R * pc_i + Tbl.p;
  const Eigen::Vector3d pc_j = Tbr.R.transpose() * (pb - Tbr.p);
  Eigen::Matrix<double, 2, 3> reduce;
  const bool ok = project(pc_j, pts_j, sqrt_info, residuals, reduce);
  if (!jacobians) return ok;

  const Eigen::Matrix3d Rr_b = Tbr.R.transpose();
  if (jacobians[0]) {
    writePose<2>(jacobians[0], reduce * Rr_b, reduce * Rr_b * Tbl.R * -skew(pc_i), Tbl.q, form);
  }
  if (jacobians[1]) {
    writePose<2>(jacobians[1], reduce * -Rr_b, reduce * skew(pc_j), Tbr.q, form);
  }
  const Eigen::Matrix<double, 2, 3> d_pc_i = reduce * Rr_b * Tbl.R;
  if (jacobians[2]) Eigen::Map<Eigen::Vector2d>{jacobians[2]} = d_pc_i * (-pts_i / (lambda * lambda));
  if (d_anchor) *d_anchor = d_pc_i;
  return ok;
}
}  // namespace reprojection_core

bool StereoSameFrameFactor::Evaluate(double const* const* parameters, double* residuals,
                                     double** jacobians) const {
  return reprojection_core::sameFrame(Pose(parameters[0]), Pose(parameters[1]), parameters[2][0], pts_i_, pts_j_,
                                      sqrt_info_, residuals, jacobians);
}

bool StereoSameFrameFactor::evaluateRight(const RigidPose* const* poses, double const* const* parameters,
                                          double* residuals, double** jacobians) const {
  return reprojection_core::sameFrame(*poses[0], *poses[1], parameters[2][0], pts_i_, pts_j_, sqrt_info_, residuals,
                                      jacobians, nullptr, PoseJacobian::kRight);
}

bool StereoSameFrameFixedExtFactor::Evaluate(double const* const* parameters, double* residuals,
                                             double** jacobians) const {
  double* J[3] = {nullptr, nullptr, jacobians ? jacobians[0] : nullptr};
  return reprojection_core::sameFrame(ext_->cam[0], ext_->cam[1], parameters[0][0], pts_i_, pts_j_, sqrt_info_,
                                      residuals, jacobians ? J : nullptr);
}

bool StereoSameFrameFixedExtFactor::evaluateRight(const RigidPose* const*, double const* const* parameters,
                                                  double* residuals, double** jacobians) const {
  return Evaluate(parameters, residuals, jacobians);  // no pose block
}

StereoPairFactor::StereoPairFactor(const Eigen::Vector3d& pts_i_norm, const Eigen::Vector3d& pts_left_j_norm,
                                   const Eigen::Vector3d& pts_right_j_norm, double sqrt_info)
    : pts_i_(pts_i_norm), pts_l_(pts_left_j_norm), pts_r_(pts_right_j_norm), sqrt_info_(sqrt_info) {}

namespace reprojection_core {
bool pair(const Pose& Ti, const Pose& Tj, const Pose& Tbl, const Pose& Tbr, double lambda,
          const Eigen::Vector3d& pts_i, const Eigen::Vector3d& pts_l, const Eigen::Vector3d& pts_r,
          double sqrt_info, double* residuals, double* const* jacobians, Eigen::Matrix<double, 4, 3>* d_anchor,
          PoseJacobian form) {
  // The chain of eqs. 24-27 up to body j is shared; it then ends in the left (mono) and the right (eq. 27) camera.
  const Eigen::Vector3d pc_i = pts_i / lambda;
  const Eigen::Vector3d pb_i = Tbl.R * pc_i + Tbl.p;
  const Eigen::Vector3d pw = Ti.R * pb_i + Ti.p;
  const Eigen::Vector3d pb_j = Tj.R.transpose() * (pw - Tj.p);
  const Eigen::Vector3d pl_j = Tbl.R.transpose() * (pb_j - Tbl.p);
  const Eigen::Vector3d pr_j = Tbr.R.transpose() * (pb_j - Tbr.p);
  Eigen::Matrix<double, 2, 3> reduce_l, reduce_r;
  const bool ok_l = project(pl_j, pts_l, sqrt_info, residuals, reduce_l);
  const bool ok_r = project(pr_j, pts_r, sqrt_info, residuals + 2, reduce_r);
  if (!jacobians) return ok_l && ok_r;

  // Rows 0-1: MonoReprojectionFactor's Jacobians; rows 2-3: StereoReprojectionFactor's.
  Eigen::Matrix<double, 4, 3> d_bj;  // d residual / d point in body j
  d_bj.topRows<2>() = reduce_l * Tbl.R.transpose();
  d_bj.bottomRows<2>() = reduce_r * Tbr.R.transpose();
  const Eigen::Matrix<double, 4, 3> d_w = d_bj * Tj.R.transpose();
  const Eigen::Matrix<double, 4, 3> d_bi = d_w * Ti.R;
  if (jacobians[0]) writePose<4>(jacobians[0], d_w, d_bi * -skew(pb_i), Ti.q, form);
  if (jacobians[1]) writePose<4>(jacobians[1], -d_w, d_bj * skew(pb_j), Tj.q, form);
  if (jacobians[2]) {  // T_b_c0 anchors both and is the left target
    Eigen::Matrix<double, 4, 3> d_t = d_bi, d_th = d_bi * Tbl.R * -skew(pc_i);
    d_t.topRows<2>() -= d_bj.topRows<2>();
    d_th.topRows<2>() += reduce_l * skew(pl_j);
    writePose<4>(jacobians[2], d_t, d_th, Tbl.q, form);
  }
  if (jacobians[3]) {  // T_b_c1: right target only
    Eigen::Matrix<double, 4, 3> d_t = Eigen::Matrix<double, 4, 3>::Zero(), d_th = Eigen::Matrix<double, 4, 3>::Zero();
    d_t.bottomRows<2>() = -d_bj.bottomRows<2>();
    d_th.bottomRows<2>() = reduce_r * skew(pr_j);
    writePose<4>(jacobians[3], d_t, d_th, Tbr.q, form);
  }
  const Eigen::Matrix<double, 4, 3> d_pc_i = d_bi * Tbl.R;
  if (jacobians[4]) Eigen::Map<Eigen::Vector4d>{jacobians[4]} = d_pc_i * (-pts_i / (lambda * lambda));
  if (d_anchor) *d_anchor = d_pc_i;
  return ok_l && ok_r;
}
}  // namespace reprojection_core

bool StereoPairFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  return reprojection_core::pair(Pose(parameters[0]), Pose(parameters[1]), Pose(parameters[2]), Pose(parameters[3]),
                                 parameters[4][0], pts_i_, pts_l_, pts_r_, sqrt_info_, residuals, jacobians);
}

bool StereoPairFactor::evaluateRight(const RigidPose* const* poses, double const* const* parameters,
                                     double* residuals, double** jacobians) const {
  return reprojection_core::pair(*poses[0], *poses[1], *poses[2], *poses[3], parameters[4][0], pts_i_, pts_l_, pts_r_,
                                 sqrt_info_, residuals, jacobians, nullptr, PoseJacobian::kRight);
}

bool StereoPairFixedExtFactor::Evaluate(double const* const* parameters, double* residuals,
                                        double** jacobians) const {
  return evaluate(Pose(parameters[0]), Pose(parameters[1]), parameters[2][0], residuals, jacobians,
                  PoseJacobian::kAmbient);
}

bool StereoPairFixedExtFactor::evaluateRight(const RigidPose* const* poses, double const* const* parameters,
                                             double* residuals, double** jacobians) const {
  return evaluate(*poses[0], *poses[1], parameters[2][0], residuals, jacobians, PoseJacobian::kRight);
}

bool StereoPairFixedExtFactor::evaluate(const RigidPose& Ti, const RigidPose& Tj, double lambda, double* residuals,
                                        double** jacobians, PoseJacobian form) const {
  double* J[5] = {jacobians ? jacobians[0] : nullptr, jacobians ? jacobians[1] : nullptr, nullptr, nullptr,
                  jacobians ? jacobians[2] : nullptr};
  return reprojection_core::pair(Ti, Tj, ext_->cam[0], ext_->cam[1], lambda, pts_i_, pts_l_, pts_r_, sqrt_info_,
                                 residuals, jacobians ? J : nullptr, nullptr, form);
}

}  // namespace vins_estimator
