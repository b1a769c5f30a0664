// The local bundle adjustment of eq. 18 over the window: builds the Ceres problem (the prior r_M, IMU factors of
// eq. 20, stereo and mono reprojection factors of eqs. 24-27 under the Cauchy loss of eq. 19), solves it with the
// inverse depths eliminated first, and writes the depths back to the landmarks. Its factor objects are pooled
// across solves.
#pragma once

#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <ceres/loss_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>

#include "vins_core/timing.h"
#include "vins_estimator/ba_problem.h"
#include "vins_estimator/estimator_config.h"
#include "vins_estimator/factors/bias_prior_factor.h"
#include "vins_estimator/factor_pool.h"
#include "vins_estimator/factors/reprojection_factor.h"
#include "vins_estimator/feature_manager.h"
#include "vins_estimator/pose_covariance.h"
#include "vins_estimator/sliding_window.h"
#include "vins_estimator/solver_options.h"
#include "vins_estimator/time_offset.h"
#include "vins_estimator/window_prior.h"
#include "vins_estimator/window_solver.h"

namespace vins_estimator {

class LocalBa {
 public:
  explicit LocalBa(const EstimatorConfig& cfg);
  ~LocalBa();

  // Solves frames 0..idx in place. keyframe: the newest frame is a keyframe (runs to convergence, see .cpp).
  // Fills the landmark count, iterations and the time split of `timing`.
  // marginalize_oldest (ba_solver: schur, with a prior): the solve also marginalizes frame 0 (pose, speed-bias and
  // the depths anchored in it) from its own linearization at its solution, over the residual blocks that touch
  // them (the same blocks and factors it solved); takeSolvedPrior() hands that prior out.
  void solve(SlidingWindow& w, int idx, FeatureManager& fm, const WindowPrior& prior, bool keyframe,
             const Eigen::Vector3d& g_w, vins_core::BackendTiming* timing, bool marginalize_oldest = false);
  // The last solve's prior of frame 0 (its cost in the solve's timing->marginalization_ms and _cpu_ms, not in
  // ba_solve_cpu_ms); null if the solve gave none (not asked, not usable, or not positive definite enough to factor).
  std::shared_ptr<MarginalizationInfo> takeSolvedPrior() { return std::move(solved_prior_); }
  // The newest frame's covariance at the last solve (before the gauge anchor; invalid when pose_covariance is off).
  const StateCovariance& newestCovariance() const { return covariance_; }
  void setStandstill(const StandstillWindow* s) { standstill_ = s; }  // zero-velocity factors (standstill.h)
  void setBiasPrior(const InitialBiasPrior* b) { bias_prior_ = b; }  // used while no prior exists

 private:
  void restartPools();
  // The window's landmarks with two or more observations, their depths in ba_depths_; returns how many.
  int collectLandmarks(FeatureManager& fm, int idx);
  void addVisualFactors(BaProblem* problem, SlidingWindow& w);
  void addObservation(BaProblem* problem, SlidingWindow& w, const Landmark& lm, size_t o, double* depth);
  std::shared_ptr<ceres::ParameterBlockOrdering> ordering(SlidingWindow& w, int idx);
  // The solve itself, by the configured solver; fills the iteration and time fields of `timing`.
  void solveCeres(ceres::Problem* problem, SlidingWindow& w, int idx, bool keyframe, vins_core::BackendTiming* timing);
  void solveSchur(bool keyframe, vins_core::BackendTiming* timing);  // on list_

  EstimatorConfig cfg_;
  double sqrt_info_;  // focal / sigma_px: the reprojection residuals' weight on the normalized plane
  std::unique_ptr<ceres::Manifold> pose_manifold_;
  std::unique_ptr<ceres::LossFunction> cauchy_;
  SmallGainStop small_gain_stop_;  // callback of the local BA (solver_options.h)
  FactorPool<MonoReprojectionFactor> mono_pool_;
  FactorPool<StereoSameFrameFactor> same_pool_;
  FactorPool<StereoPairFactor> pair_pool_;
  // estimate_extrinsic: false: the extrinsics are constants of the visual factors, not parameter blocks.
  FixedExtrinsics fixed_ext_;
  FactorPool<MonoFixedExtFactor> mono_fixed_pool_;
  FactorPool<StereoSameFrameFixedExtFactor> same_fixed_pool_;
  FactorPool<StereoPairFixedExtFactor> pair_fixed_pool_;
  TimeOffsetFactorPools td_pools_;  // estimate_td: the visual factors with the td block (time_offset.h)
  ImageMotion motion_;              // the observations' velocities for td, at the solve's start (time_offset.h)
  std::vector<Landmark*> ba_landmarks_;  // the local BA's landmarks, id order
  const StandstillWindow* standstill_ = nullptr;
  const InitialBiasPrior* bias_prior_ = nullptr;
  std::vector<double> ba_depths_;        // their inverse depths during the solve (contiguous: see collectLandmarks)
  StateCovariance covariance_;
  WindowSolver window_solver_;           // ba_solver: schur; keeps its buffers across updates
  std::vector<double*> depth_blocks_;    // &ba_depths_[u], the blocks it eliminates
  ResidualList list_;                    // ba_solver: schur: the window's residual blocks, kept across updates
  std::shared_ptr<MarginalizationInfo> solved_prior_;  // marginalize_oldest: see takeSolvedPrior()
  std::shared_ptr<MarginalizationInfo> marginalizeSolved();  // from window_solver_, while the factors live
};

}  // namespace vins_estimator
