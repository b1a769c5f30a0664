// The time-offset visual factors: the observations shifted by td along their velocities, then the chains of
// reprojection_core.h; d residual / d td from the shifted anchor ray (d_anchor) and the shifted targets.
#include "vins_estimator/factors/time_offset_factor.h"

#include <vector>

#include "vins_estimator/factors/reprojection_core.h"

namespace vins_estimator {

void TimeOffsetFactor::set(VisualKind kind, const TdObservation& obs, double sqrt_info, const FixedExtrinsics* ext) {
  std::vector<int32_t>* sizes = mutable_parameter_block_sizes();
  const bool layout_changed = sizes->empty() || kind != kind_ || (ext == nullptr) != (ext_ == nullptr);
  kind_ = kind, obs_ = obs, sqrt_info_ = sqrt_info, ext_ = ext;
  if (!layout_changed) return;  // pooled factors keep their layout
  sizes->clear();
  if (kind != VisualKind::kSameFrame) sizes->insert(sizes->end(), {7, 7});
  if (!ext) sizes->insert(sizes->end(), kind == VisualKind::kMono ? 1 : 2, 7);
  sizes->insert(sizes->end(), {1, 1});  // inv_depth, td
  set_num_residuals(kind == VisualKind::kPair ? 4 : 2);
}

namespace {
// d residual / d td of one residual of R rows: the anchor ray pts_i / lambda moves by -vel_i / lambda, each target
// observation by -vel_j (the residual is sqrt_info * (projection - observation)).
template <int R>
void writeTdJacobian(const Eigen::Matrix<double, R, 3>& d_anchor, const TdObservation& obs, double lambda,
                     double sqrt_info, double* out) {
  const Eigen::Vector3d d_ray(-obs.vel_i.x() / lambda, -obs.vel_i.y() / lambda, 0.0);
  Eigen::Map<Eigen::Matrix<double, R, 1>> J(out);
  J = d_anchor * d_ray;
  for (int r = 0; r < R; r += 2) J.template segment<2>(r) += sqrt_info * obs.vel_j;
}
}  // namespace

bool TimeOffsetFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  return evaluate(nullptr, parameters, residuals, jacobians, PoseJacobian::kAmbient);
}

bool TimeOffsetFactor::evaluateRight(const RigidPose* const* poses, double const* const* parameters,
                                     double* residuals, double** jacobians) const {
  return evaluate(poses, parameters, residuals, jacobians, PoseJacobian::kRight);
}

bool TimeOffsetFactor::evaluate(const RigidPose* const* poses, double const* const* parameters, double* residuals,
                                double** jacobians, PoseJacobian form) const {
  // Block indices of this layout (-1: not a block).
  int b = 0;
  const int bi = kind_ != VisualKind::kSameFrame ? b++ : -1, bj = bi >= 0 ? b++ : -1;
  const int be0 = !ext_ ? b++ : -1, be1 = !ext_ && kind_ != VisualKind::kMono ? b++ : -1;
  const int bd = b++, bt = b++;
  auto J = [&](int k) { return jacobians && k >= 0 ? jacobians[k] : nullptr; };
  // The pose of block k: the caller's, or built here (in `own`).
  RigidPose own[4];
  int owned = 0;
  auto pose = [&](int k) -> const RigidPose& {
    if (poses) return *poses[k];
    own[owned] = RigidPose(parameters[k]);
    return own[owned++];
  };
  const double lambda = parameters[bd][0], td = parameters[bt][0];
  const RigidPose& Tbl = ext_ ? ext_->cam[0] : pose(be0);
  const Eigen::Vector3d pts_i = shiftByTd(obs_.pts_i, obs_.vel_i, td - obs_.td_i);
  const Eigen::Vector3d pts_l = shiftByTd(obs_.pts_l, obs_.vel_j, td - obs_.td_j);
  const Eigen::Vector3d pts_r = shiftByTd(obs_.pts_r, obs_.vel_j, td - obs_.td_j);
  if (kind_ == VisualKind::kMono) {
    double* Jc[4] = {J(bi), J(bj), J(be0), J(bd)};
    Eigen::Matrix<double, 2, 3> d_anchor;
    const bool ok = reprojection_core::mono(pose(bi), pose(bj), Tbl, lambda, pts_i, pts_l, sqrt_info_, residuals,
                                            jacobians ? Jc : nullptr, &d_anchor, form);
    if (J(bt)) writeTdJacobian<2>(d_anchor, obs_, lambda, sqrt_info_, J(bt));
    return ok;
  }
  const RigidPose& Tbr = ext_ ? ext_->cam[1] : pose(be1);
  if (kind_ == VisualKind::kSameFrame) {
    double* Jc[3] = {J(be0), J(be1), J(bd)};
    Eigen::Matrix<double, 2, 3> d_anchor;
    const bool ok = reprojection_core::sameFrame(Tbl, Tbr, lambda, pts_i, pts_r, sqrt_info_, residuals,
                                                 jacobians ? Jc : nullptr, &d_anchor, form);
    if (J(bt)) writeTdJacobian<2>(d_anchor, obs_, lambda, sqrt_info_, J(bt));
    return ok;
  }
  double* Jc[5] = {J(bi), J(bj), J(be0), J(be1), J(bd)};
  Eigen::Matrix<double, 4, 3> d_anchor;
  const RigidPose& Ti = pose(bi);
  const RigidPose& Tj = pose(bj);
  const bool ok = reprojection_core::pair(Ti, Tj, Tbl, Tbr, lambda, pts_i, pts_l, pts_r, sqrt_info_, residuals,
                                          jacobians ? Jc : nullptr, &d_anchor, form);
  if (J(bt)) writeTdJacobian<4>(d_anchor, obs_, lambda, sqrt_info_, J(bt));
  return ok;
}

}  // namespace vins_estimator
