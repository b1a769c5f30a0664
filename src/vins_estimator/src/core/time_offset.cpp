// The time offset td in the window's visual residuals (time_offset.h).
#include "vins_estimator/time_offset.h"

namespace vins_estimator {

void ImageMotion::update(const SlidingWindow& w, int idx) {
  const WindowPoses poses = w.poses(idx);
  cams_ = CameraPoses(poses);
  const Eigen::Matrix3d R_c_b = poses.R_b_c[0].transpose();
  w_c_.resize(idx + 1);
  v_c_.resize(idx + 1);
  frame_td_.resize(idx + 1);
  for (int k = 0; k <= idx; ++k) {
    frame_td_[k] = w.frameTd(k);
    const NavState s = w.state(k);
    const Eigen::Vector3d w_b = w.gyro(k) - s.b_g;
    w_c_[k] = R_c_b * w_b;
    v_c_[k] = R_c_b * (poses.R[k].transpose() * s.v + w_b.cross(poses.p_b_c[0]));
  }
  memo_ = AnchorMemo();
}

const Eigen::Vector3d& ImageMotion::anchorPoint(const Landmark& lm) const {
  const Eigen::Vector3d& left = lm.obs[0].left;
  if (memo_.frame != lm.start_frame || memo_.inv_depth != lm.inv_depth || memo_.left != left) {
    memo_.frame = lm.start_frame;
    memo_.inv_depth = lm.inv_depth;
    memo_.left = left;
    memo_.X = cams_.R_w_c(lm.start_frame, 0) * (left / lm.inv_depth) + cams_.p_w_c(lm.start_frame, 0);
  }
  return memo_.X;
}

Eigen::Vector2d ImageMotion::velocity(const Landmark& lm, size_t o) const {
  const int j = lm.start_frame + static_cast<int>(o);
  if (lm.inv_depth <= 0.0 || j >= static_cast<int>(w_c_.size())) return Eigen::Vector2d::Zero();
  const Eigen::Vector3d P = cams_.R_w_c(j, 0).transpose() * (anchorPoint(lm) - cams_.p_w_c(j, 0));
  if (P.z() <= 1e-3) return Eigen::Vector2d::Zero();
  // dP_c/dt = -w_c x P_c - R_c_b (R_b_w v_w + w_b x p_b_c)
  const Eigen::Vector3d dP = -w_c_[j].cross(P) - v_c_[j];
  return Eigen::Vector2d(dP.x() - P.x() / P.z() * dP.z(), dP.y() - P.y() / P.z() * dP.z()) / P.z();
}

Eigen::Vector2d ImageMotion::shift(const Landmark& lm, size_t o, double td) const {
  const double dt = td - frame_td_[lm.start_frame + static_cast<int>(o)];
  return dt == 0.0 ? Eigen::Vector2d::Zero() : Eigen::Vector2d(dt * velocity(lm, o));
}

FeatureObservation shiftedObservation(const ImageMotion& m, const Landmark& lm, size_t o, double td) {
  FeatureObservation s = lm.obs[o];
  const int k = lm.start_frame + static_cast<int>(o);
  if (m.empty() || td == m.frameTd(k)) return s;  // empty: estimate_td false, every frame re-stamped by td
  const Eigen::Vector2d v = m.velocity(lm, o);
  s.left = shiftByTd(s.left, v, td - m.frameTd(k));
  s.right = shiftByTd(s.right, v, td - m.frameTd(k));  // the left track's velocity (time_offset_factor.h)
  return s;
}

bool visualResidual(const ImageMotion& m, const Landmark& lm, size_t o, VisualKind* kind, TdObservation* obs) {
  const FeatureObservation& anchor = lm.obs[0];
  const FeatureObservation& ob = lm.obs[o];
  if (o == 0 && !ob.has_right) return false;
  *kind = o == 0 ? VisualKind::kSameFrame : ob.has_right ? VisualKind::kPair : VisualKind::kMono;
  obs->pts_i = anchor.left;
  obs->vel_i = m.velocity(lm, 0);
  obs->pts_l = ob.left;
  obs->pts_r = ob.right;
  obs->vel_j = m.velocity(lm, o);
  obs->td_i = m.frameTd(lm.start_frame);
  obs->td_j = m.frameTd(lm.start_frame + static_cast<int>(o));
  return true;
}

int timeOffsetBlocks(VisualKind kind, SlidingWindow& w, int i, int j, bool with_ext, double* depth, double* out[6]) {
  int n = 0;
  if (kind != VisualKind::kSameFrame) out[n++] = w.pose(i), out[n++] = w.pose(j);
  if (with_ext) {
    out[n++] = w.extrinsic(0);
    if (kind != VisualKind::kMono) out[n++] = w.extrinsic(1);
  }
  out[n++] = depth;
  out[n++] = w.timeOffset();
  return n;
}

void TimeOffsetFactorPools::restart() {
  for (auto& by_kind : pools_)
    for (auto& pool : by_kind) pool.restart();
}

TimeOffsetFactor* TimeOffsetFactorPools::get(VisualKind kind, const TdObservation& obs, double sqrt_info,
                                             const FixedExtrinsics* ext) {
  return pools_[static_cast<int>(kind)][ext ? 1 : 0].get(kind, obs, sqrt_info, ext);
}

void addTimeOffsetResidual(BaProblem* problem, TimeOffsetFactorPools* pools, SlidingWindow& w,
                           const ImageMotion& m, const Landmark& lm, size_t o, double* depth, double sqrt_info,
                           const FixedExtrinsics* ext, ceres::LossFunction* loss) {
  VisualKind kind;
  TdObservation obs;
  if (!visualResidual(m, lm, o, &kind, &obs)) return;
  double* blocks[6];
  const int n = timeOffsetBlocks(kind, w, lm.start_frame, lm.start_frame + static_cast<int>(o), ext == nullptr, depth,
                                 blocks);
  problem->AddResidualBlock(pools->get(kind, obs, sqrt_info, ext), loss, blocks, n);
}

}  // namespace vins_estimator
