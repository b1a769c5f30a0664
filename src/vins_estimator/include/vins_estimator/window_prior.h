// The marginalization prior r_M of eq. 18 over the window's blocks, and the two ways the window slides: a keyframe
// marginalizes the oldest frame (its pose, speed-bias and the depths anchored in it) into the prior by the Schur
// complement; a non-keyframe drops the second newest frame, and removes its states from the prior if it holds them.
#pragma once

#include <memory>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>
#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

#include "vins_estimator/estimator_config.h"
#include "vins_estimator/factors/bias_prior_factor.h"
#include "vins_estimator/feature_manager.h"
#include "vins_estimator/marginalization.h"
#include "vins_estimator/sliding_window.h"
#include "vins_estimator/standstill.h"

namespace vins_estimator {

class ImageMotion;  // time_offset.h

class WindowPrior {
 public:
  explicit WindowPrior(const EstimatorConfig& cfg);

  bool exists() const { return prior_ != nullptr; }
  bool usable() const { return prior_ && prior_->valid; }
  void clear();
  // A new residual of the prior over blocks() for the local BA (the caller owns it).
  ceres::CostFunction* newFactor() const { return new MarginalizationFactor(prior_); }
  const std::vector<double*>& blocks() const { return blocks_; }

  // Before frames 1..idx move down (keyframe): prior, IMU factor 0 -> 1 and the visual factors of the landmarks
  // anchored in frame 0 are linearized and frame 0's blocks marginalized.
  void marginalizeOldest(SlidingWindow& w, int idx, FeatureManager& fm, const Eigen::Vector3d& g_w);
  // The same from a prior the local BA prepared at its solution (LocalBa::marginalizeSolved, already moved with
  // the gauge anchor); an unusable one drops the prior, as in marginalizeOldest.
  void adoptSolved(const std::shared_ptr<MarginalizationInfo>& info, SlidingWindow& w, int idx);
  // Before frame idx replaces idx - 1 (non-keyframe).
  void marginalizeSecondNewest(SlidingWindow& w, int idx);
  void setStandstill(const StandstillWindow* s) { standstill_ = s; }  // frame 0's zero-velocity factors
  void setBiasPrior(const InitialBiasPrior* b) { bias_prior_ = b; }  // frame 0's biases, into the first prior

 private:
  // Schur-complements info (eq. 18) and makes it the prior, its kept blocks moved by shift; drops it if unusable.
  void adopt(const std::shared_ptr<MarginalizationInfo>& info, std::unordered_map<long, double*>& shift);

  // The initial bias prior and the extrinsic guess, which only the first prior carries (window_prior.cpp).
  void addFirstPriorTerms(MarginalizationInfo* info, SlidingWindow& w) const;

  // Observation o of lm (anchored in frame 0) with the td block (estimate_td): pose 0 and the depth marginalized.
  void addTimeOffsetResidual(MarginalizationInfo* info, SlidingWindow& w, const ImageMotion& m, Landmark& lm,
                             size_t o, ceres::LossFunction* loss) const;

  bool window_system_;  // ba_solver: schur: the marginalization on the window solver's system (marginalization.h)
  bool estimate_extrinsic_;
  bool estimate_td_;
  double ext_sigma_trans_, ext_sigma_rot_;  // [m], [rad]: ExtrinsicPriorFactor of the first prior
  double cauchy_scale_;  // eq. 19
  double sqrt_info_;     // focal / sigma_px, as in the local BA
  std::shared_ptr<MarginalizationInfo> prior_;
  std::vector<double*> blocks_;  // addresses in the SlidingWindow
  const StandstillWindow* standstill_ = nullptr;
  const InitialBiasPrior* bias_prior_ = nullptr;
};

}  // namespace vins_estimator
