#include "vins_estimator/window_prior.h"

#include <ceres/loss_function.h>

#include <cmath>
#include <exception>

#include "vins_estimator/factors/extrinsic_prior_factor.h"
#include "vins_estimator/factors/imu_factor.h"
#include "vins_estimator/factors/reprojection_factor.h"
#include "vins_estimator/time_offset.h"

namespace vins_estimator {

namespace {
// Linearize and Schur-complement; false if there was nothing to drop or the result is not usable.
bool finishMarginalization(MarginalizationInfo* info) {
  try {
    info->preMarginalize();
    info->marginalize();
  } catch (const std::exception&) {
    return false;
  }
  return info->valid;
}

long key(double* block) { return reinterpret_cast<long>(block); }

// Where the kept blocks move when frame 0 leaves: frames 1..idx down by one; extrinsics and td stay.
std::unordered_map<long, double*> oldestShift(SlidingWindow& w, int idx) {
  std::unordered_map<long, double*> shift;
  for (int k = 1; k <= idx; ++k) {
    shift[key(w.pose(k))] = w.pose(k - 1);
    shift[key(w.speedBias(k))] = w.speedBias(k - 1);
  }
  for (int c = 0; c < 2; ++c) shift[key(w.extrinsic(c))] = w.extrinsic(c);
  shift[key(w.timeOffset())] = w.timeOffset();
  return shift;
}
}  // namespace

WindowPrior::WindowPrior(const EstimatorConfig& cfg)
    : window_system_(cfg.ba_solver == BaSolver::kSchur),
      estimate_extrinsic_(cfg.estimate_extrinsic),
      estimate_td_(cfg.estimate_td),
      ext_sigma_trans_(cfg.extrinsic_prior_trans_m),
      ext_sigma_rot_(cfg.extrinsic_prior_rot_deg * M_PI / 180.0),
      cauchy_scale_(cfg.cauchy_scale),
      sqrt_info_(cfg.focal() / cfg.reprojection_sigma_px) {}

void WindowPrior::clear() {
  prior_.reset();
  blocks_.clear();
}

// What only the first prior carries, once (the later priors inherit it): the prior on the initialized biases
// (bias_prior_factor.h), and the configured extrinsics with their uncertainty, since they become free after it
// (local_ba.cpp) and were held constant until now.
void WindowPrior::addFirstPriorTerms(MarginalizationInfo* info, SlidingWindow& w) const {
  if (bias_prior_ && bias_prior_->armed())
    info->addResidualBlock(ResidualBlockInfo(bias_prior_->newFactor(), nullptr, {w.speedBias(0)}, {0}));
  for (int c = 0; c < 2 && estimate_extrinsic_; ++c)
    info->addResidualBlock(ResidualBlockInfo(new ExtrinsicPriorFactor(w.extrinsic(c), ext_sigma_trans_, ext_sigma_rot_),
                                             nullptr, {w.extrinsic(c)}, {}));
}

// Frame 0 and what is anchored in it leave the window into the prior of eq. 18.
void WindowPrior::marginalizeOldest(SlidingWindow& w, int idx, FeatureManager& fm, const Eigen::Vector3d& g_w) {
  auto info = std::make_shared<MarginalizationInfo>();
  info->setUseWindowSystem(window_system_);
  // Fixed extrinsics stay out of the prior: the local BA never moves them, so their columns would only cost.
  if (!estimate_extrinsic_)
    for (int c = 0; c < 2; ++c) info->setConstantBlock(w.extrinsic(c));
  ceres::CauchyLoss loss(cauchy_scale_);
  if (usable()) {
    std::vector<int> drop;
    for (size_t b = 0; b < blocks_.size(); ++b)
      if (blocks_[b] == w.pose(0) || blocks_[b] == w.speedBias(0)) drop.push_back(int(b));
    info->addResidualBlock(ResidualBlockInfo(new MarginalizationFactor(prior_), nullptr, blocks_, drop));
  } else {
    addFirstPriorTerms(info.get(), w);
  }
  if (standstill_) standstill_->addToMarginalization(info.get(), w);
  if (w.pre(1))  // never dropped: keyframe_policy.h bounds the interval
    info->addResidualBlock(ResidualBlockInfo(new ImuFactor(w.pre(1).get(), g_w), nullptr,
                                             {w.pose(0), w.speedBias(0), w.pose(1), w.speedBias(1)}, {0, 1}));
  const double sqrt_info = sqrt_info_;
  double* ext0 = w.extrinsic(0);
  double* ext1 = w.extrinsic(1);
  ImageMotion motion;
  if (estimate_td_) motion.update(w, idx);
  for (auto& kv : fm.landmarks()) {
    Landmark& lm = kv.second;
    if (lm.start_frame != 0 || !lm.triangulated || lm.obs.size() < 2) continue;
    // td held constant: the observations shifted to the states' times (time_offset.h).
    const Eigen::Vector3d pts_i = shiftedObservation(motion, lm, 0, w.td()).left;
    for (size_t o = 0; o < lm.obs.size() && static_cast<int>(o) <= idx; ++o) {
      if (estimate_td_) {
        addTimeOffsetResidual(info.get(), w, motion, lm, o, &loss);
        continue;
      }
      const int j = static_cast<int>(o);
      const FeatureObservation ob = shiftedObservation(motion, lm, o, w.td());
      // The same blocks as in the local BA (the pair in one block, one Cauchy loss on it), eqs. 24-27.
      if (o > 0 && ob.has_right)
        info->addResidualBlock(ResidualBlockInfo(new StereoPairFactor(pts_i, ob.left, ob.right, sqrt_info), &loss,
                                                 {w.pose(0), w.pose(j), ext0, ext1, &lm.inv_depth}, {0, 4}));
      else if (o > 0)
        info->addResidualBlock(ResidualBlockInfo(new MonoReprojectionFactor(pts_i, ob.left, sqrt_info), &loss,
                                                 {w.pose(0), w.pose(j), ext0, &lm.inv_depth}, {0, 3}));
      else if (ob.has_right)
        info->addResidualBlock(ResidualBlockInfo(new StereoSameFrameFactor(pts_i, ob.right, sqrt_info), &loss,
                                                 {ext0, ext1, &lm.inv_depth}, {2}));
    }
  }
  std::unordered_map<long, double*> shift = oldestShift(w, idx);
  adopt(info, shift);
}

void WindowPrior::adoptSolved(const std::shared_ptr<MarginalizationInfo>& info, SlidingWindow& w, int idx) {
  if (!info || !info->valid) {
    clear();
    return;
  }
  std::unordered_map<long, double*> shift = oldestShift(w, idx);
  blocks_ = info->getParameterBlocks(shift);
  prior_ = info;
}

void WindowPrior::addTimeOffsetResidual(MarginalizationInfo* info, SlidingWindow& w, const ImageMotion& m,
                                        Landmark& lm, size_t o, ceres::LossFunction* loss) const {
  VisualKind kind;
  TdObservation obs;
  if (!visualResidual(m, lm, o, &kind, &obs)) return;
  double* blocks[6];
  const int n = timeOffsetBlocks(kind, w, 0, static_cast<int>(o), true, &lm.inv_depth, blocks);
  // Pose 0 (first block unless same-frame) and the depth (second last) leave; the extrinsics and td stay.
  std::vector<int> drop{n - 2};
  if (kind != VisualKind::kSameFrame) drop.insert(drop.begin(), 0);
  info->addResidualBlock(ResidualBlockInfo(new TimeOffsetFactor(kind, obs, sqrt_info_, nullptr), loss,
                                           std::vector<double*>(blocks, blocks + n), drop));
}

void WindowPrior::adopt(const std::shared_ptr<MarginalizationInfo>& info, std::unordered_map<long, double*>& shift) {
  // An unusable Schur complement drops the prior rather than keep a wrong one.
  if (!finishMarginalization(info.get())) {
    clear();
    return;
  }
  blocks_ = info->getParameterBlocks(shift);
  prior_ = info;
  prior_->factors.clear();  // only marginalize() reads them; keeps old priors from chaining in memory
}

// Dropping the second newest frame: its measurements are discarded (IMU merged), but if the prior holds its
// states they are marginalized out of the prior so it stays consistent.
void WindowPrior::marginalizeSecondNewest(SlidingWindow& w, int idx) {
  const int drop_k = idx - 1;
  if (!usable()) return;
  std::vector<int> drop;
  for (size_t b = 0; b < blocks_.size(); ++b) {
    // The speed-bias block cannot stay: the merged IMU factor now links drop_k - 1 to the newest frame.
    if (blocks_[b] == w.speedBias(drop_k)) drop.push_back(int(b));
    if (blocks_[b] == w.pose(drop_k)) drop.push_back(int(b));
  }
  std::unordered_map<long, double*> shift;
  for (int k = 0; k <= idx; ++k) {
    if (k == drop_k) continue;
    shift[key(w.pose(k))] = k == idx ? w.pose(drop_k) : w.pose(k);
    shift[key(w.speedBias(k))] = k == idx ? w.speedBias(drop_k) : w.speedBias(k);
  }
  for (int c = 0; c < 2; ++c) shift[key(w.extrinsic(c))] = w.extrinsic(c);
  shift[key(w.timeOffset())] = w.timeOffset();
  if (drop.empty()) {
    // Nothing of the dropped frame in the prior: only the newest frame's blocks move.
    for (auto& b : blocks_) b = shift.at(key(b));
    // MarginalizationInfo keeps the pre-shift addresses only for bookkeeping; the factor uses blocks().
    return;
  }
  auto info = std::make_shared<MarginalizationInfo>();
  info->setUseWindowSystem(window_system_);
  info->addResidualBlock(ResidualBlockInfo(new MarginalizationFactor(prior_), nullptr, blocks_, drop));
  adopt(info, shift);
}

}  // namespace vins_estimator
