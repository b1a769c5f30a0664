// The time offset td in the window's visual residuals (time_offset.h).
#include "vins_estimator/time_offset.h"

namespace vins_estimator {

Eigen::Vector2d observationVelocity(const Landmark& lm, size_t o) {
  const Eigen::Vector2d& v = lm.obs[o].velocity;
  return v.isZero() && o + 1 < lm.obs.size() ? lm.obs[o + 1].velocity : v;
}

FeatureObservation shiftedObservation(const Landmark& lm, size_t o, double td) {
  FeatureObservation s = lm.obs[o];
  if (td == 0.0) return s;
  const Eigen::Vector2d v = observationVelocity(lm, o);
  s.left = shiftByTd(s.left, v, td);
  s.right = shiftByTd(s.right, v, td);  // the left track's velocity (time_offset_factor.h)
  return s;
}

bool visualResidual(const Landmark& lm, size_t o, VisualKind* kind, TdObservation* obs) {
  const FeatureObservation& anchor = lm.obs[0];
  const FeatureObservation& ob = lm.obs[o];
  if (o == 0 && !ob.has_right) return false;
  *kind = o == 0 ? VisualKind::kSameFrame : ob.has_right ? VisualKind::kPair : VisualKind::kMono;
  obs->pts_i = anchor.left;
  obs->vel_i = observationVelocity(lm, 0);
  obs->pts_l = ob.left;
  obs->pts_r = ob.right;
  obs->vel_j = observationVelocity(lm, o);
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

void addTimeOffsetResidual(ceres::Problem* problem, TimeOffsetFactorPools* pools, SlidingWindow& w,
                           const Landmark& lm, size_t o, double* depth, double sqrt_info, const FixedExtrinsics* ext,
                           ceres::LossFunction* loss) {
  VisualKind kind;
  TdObservation obs;
  if (!visualResidual(lm, o, &kind, &obs)) return;
  double* blocks[6];
  const int n = timeOffsetBlocks(kind, w, lm.start_frame, lm.start_frame + static_cast<int>(o), ext == nullptr, depth,
                                 blocks);
  problem->AddResidualBlock(pools->get(kind, obs, sqrt_info, ext), loss, blocks, n);
}

}  // namespace vins_estimator
