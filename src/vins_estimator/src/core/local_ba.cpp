#include "vins_estimator/local_ba.h"

#include <ceres/ceres.h>

#include <exception>
#include <string>
#include <utility>

#include "vins_core/stopwatch.h"
#include "vins_estimator/factors/imu_factor.h"
#include "vins_estimator/factors/pose_manifold.h"

namespace vins_estimator {

using vins_core::threadCpuMs;

LocalBa::LocalBa(const EstimatorConfig& cfg)
    : cfg_(cfg),
      sqrt_info_(cfg.focal() / cfg.reprojection_sigma_px),
      pose_manifold_(makePoseManifold()),
      cauchy_(new ceres::CauchyLoss(cfg.cauchy_scale)),
      small_gain_stop_(cfg.ba_small_gain) {}

LocalBa::~LocalBa() = default;

void LocalBa::restartPools() {
  mono_pool_.restart();
  same_pool_.restart();
  pair_pool_.restart();
  mono_fixed_pool_.restart();
  same_fixed_pool_.restart();
  pair_fixed_pool_.restart();
  td_pools_.restart();
}

int LocalBa::collectLandmarks(FeatureManager& fm, int idx) {
  // The depths are solved in one contiguous buffer in landmark-id order: Ceres orders the blocks of an elimination
  // group by address, so depths scattered over the heap would make the Schur sums (and the trajectory) depend on
  // where malloc put them, which varies with thread timing. Same input, same trajectory.
  ba_landmarks_.clear();
  for (auto& kv : fm.landmarks()) {
    const Landmark& lm = kv.second;
    if (lm.triangulated && lm.obs.size() >= 2 && lm.start_frame <= idx) ba_landmarks_.push_back(&kv.second);
  }
  ba_depths_.resize(ba_landmarks_.size());
  return static_cast<int>(ba_landmarks_.size());
}

// Observation o of lm (in frame start_frame + o) as one residual block, eqs. 24-27.
void LocalBa::addObservation(BaProblem* problem, SlidingWindow& w, const Landmark& lm, size_t o,
                             double* depth) {
  const bool fixed_ext = !cfg_.estimate_extrinsic;
  ceres::LossFunction* loss = cauchy_.get();
  if (cfg_.estimate_td) {
    addTimeOffsetResidual(problem, &td_pools_, w, motion_, lm, o, depth, sqrt_info_, fixed_ext ? &fixed_ext_ : nullptr,
                          loss);
    return;
  }
  const int i = lm.start_frame;
  const int j = i + static_cast<int>(o);
  // td held constant: the plain factors on the observations shifted to the states' times (time_offset.h).
  const Eigen::Vector3d pts_i = shiftedObservation(motion_, lm, 0, w.td()).left;
  const FeatureObservation ob = shiftedObservation(motion_, lm, o, w.td());
  if (o > 0 && ob.has_right) {  // left_i -> left_j stacked on left_i -> right_j (eqs. 24-27), one block
    if (fixed_ext)
      problem->AddResidualBlock(pair_fixed_pool_.get(pts_i, ob.left, ob.right, sqrt_info_, &fixed_ext_), loss,
                                w.pose(i), w.pose(j), depth);
    else
      problem->AddResidualBlock(pair_pool_.get(pts_i, ob.left, ob.right, sqrt_info_), loss, w.pose(i), w.pose(j),
                                w.extrinsic(0), w.extrinsic(1), depth);
  } else if (o > 0) {  // left_i -> left_j only (no right observation in frame j)
    if (fixed_ext)
      problem->AddResidualBlock(mono_fixed_pool_.get(pts_i, ob.left, sqrt_info_, &fixed_ext_), loss, w.pose(i),
                                w.pose(j), depth);
    else
      problem->AddResidualBlock(mono_pool_.get(pts_i, ob.left, sqrt_info_), loss, w.pose(i), w.pose(j),
                                w.extrinsic(0), depth);
  } else if (ob.has_right) {  // left_i -> right_i (eq. 27 with i = j)
    if (fixed_ext)
      problem->AddResidualBlock(same_fixed_pool_.get(pts_i, ob.right, sqrt_info_, &fixed_ext_), loss, depth);
    else
      problem->AddResidualBlock(same_pool_.get(pts_i, ob.right, sqrt_info_), loss, w.extrinsic(0), w.extrinsic(1),
                                depth);
  }
}

void LocalBa::addVisualFactors(BaProblem* problem, SlidingWindow& w) {
  for (size_t u = 0; u < ba_landmarks_.size(); ++u) {
    const Landmark& lm = *ba_landmarks_[u];
    double* depth = &ba_depths_[u];
    *depth = lm.inv_depth;
    problem->AddParameterBlock(depth, 1);
    for (size_t o = 0; o < lm.obs.size(); ++o) addObservation(problem, w, lm, o, depth);
  }
}

// Landmarks (1-dim inverse depths) are eliminated first: the reduced system holds poses and speed-biases.
std::shared_ptr<ceres::ParameterBlockOrdering> LocalBa::ordering(SlidingWindow& w, int idx) {
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (double& d : ba_depths_) ordering->AddElementToGroup(&d, 0);
  for (int k = 0; k <= idx; ++k) {
    ordering->AddElementToGroup(w.pose(k), 1);
    ordering->AddElementToGroup(w.speedBias(k), 1);
  }
  for (int c = 0; c < 2 && cfg_.estimate_extrinsic; ++c) ordering->AddElementToGroup(w.extrinsic(c), 1);
  if (cfg_.estimate_td) ordering->AddElementToGroup(w.timeOffset(), 1);
  return ordering;
}

// The small-gain stop only on a non-keyframe update: its frame's observations are dropped after the solve and
// nothing is linearized at this estimate (the prior is only re-marginalized), so the next update finishes the
// convergence; a keyframe update fixes its estimate in the prior of the oldest frame and runs to convergence.
void LocalBa::solveCeres(ceres::Problem* problem, SlidingWindow& w, int idx, bool keyframe,
                         vins_core::BackendTiming* timing) {
  ceres::Solver::Options opt = localBaSolverOptions(cfg_, keyframe ? nullptr : &small_gain_stop_);
  opt.linear_solver_ordering = ordering(w, idx);
  ceres::Solver::Summary summary;
  ceres::Solve(opt, problem, &summary);
  timing->ceres_preprocessor_ms = 1e3 * summary.preprocessor_time_in_seconds;
  timing->ceres_minimizer_ms = 1e3 * summary.minimizer_time_in_seconds;
  timing->ceres_postprocessor_ms = 1e3 * summary.postprocessor_time_in_seconds;
  timing->ceres_linear_solver_ms = 1e3 * summary.linear_solver_time_in_seconds;
  timing->ceres_residual_ms = 1e3 * summary.residual_evaluation_time_in_seconds;
  timing->ceres_jacobian_ms = 1e3 * summary.jacobian_evaluation_time_in_seconds;
  // iterations[0] is the evaluation at the start point, not a step.
  timing->ba_iterations = summary.iterations.empty() ? 0 : static_cast<int>(summary.iterations.size()) - 1;
  timing->ba_jacobian_evals = summary.num_jacobian_evaluations;
  // Ceres ends a capped solve with NO_CONVERGENCE and "Maximum solver time reached."
  timing->ba_time_capped = summary.termination_type == ceres::NO_CONVERGENCE &&
                           summary.message.find("Maximum solver time") != std::string::npos;
}

// The same steps on the reduced camera system (window_solver.h). Its split goes into the ceres_* fields: setup as
// the preprocessor, the rest as the minimizer.
void LocalBa::solveSchur(bool keyframe, vins_core::BackendTiming* timing) {
  depth_blocks_.resize(ba_depths_.size());
  for (size_t u = 0; u < ba_depths_.size(); ++u) depth_blocks_[u] = &ba_depths_[u];
  WindowSolverSummary summary;
  window_solver_.solve(list_, depth_blocks_, windowSolverOptions(cfg_, keyframe ? nullptr : &small_gain_stop_),
                       &summary);
  timing->ceres_preprocessor_ms = summary.setup_ms;
  timing->ceres_minimizer_ms = summary.total_ms - summary.setup_ms;
  timing->ceres_postprocessor_ms = 0.0;
  timing->ceres_linear_solver_ms = summary.linear_solver_ms;
  timing->ceres_residual_ms = summary.residual_ms;
  timing->ceres_jacobian_ms = summary.jacobian_ms;
  timing->ba_iterations = summary.iterations;
  timing->ba_jacobian_evals = summary.jacobian_evals;
  timing->ba_time_capped = summary.time_capped;
}

void LocalBa::solve(SlidingWindow& w, int idx, FeatureManager& fm, const WindowPrior& prior, bool keyframe,
                    const Eigen::Vector3d& g_w, vins_core::BackendTiming* timing, bool marginalize_oldest) {
  const double build_cpu0 = threadCpuMs();
  ceres::Problem::Options popt;
  popt.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  popt.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  // The visual factors come from the pools (no new/delete per update); the few others are owned here.
  popt.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  std::vector<std::unique_ptr<ceres::CostFunction>> owned;  // outlives the problem
  auto own = [&owned](ceres::CostFunction* f) {
    owned.emplace_back(f);
    return f;
  };
  restartPools();
  solved_prior_.reset();
  if (cfg_.estimate_td) motion_.update(w, idx);
  const bool fixed_ext = !cfg_.estimate_extrinsic;
  for (int c = 0; c < 2; ++c) fixed_ext_.set(c, w.extrinsic(c));
  popt.disable_all_safety_checks = true;  // blocks and sizes are ours and fixed; the checks cost per residual
  ceres::Problem problem(popt);
  // schur: the blocks go into list_ only, unless the covariance (which reads a ceres::Problem) is asked for.
  const bool schur = cfg_.ba_solver == BaSolver::kSchur;
  BaProblem ba(!schur || cfg_.pose_covariance ? &problem : nullptr, schur ? &list_ : nullptr);
  for (int k = 0; k <= idx; ++k) {
    ba.AddParameterBlock(w.pose(k), 7, pose_manifold_.get());
    ba.AddParameterBlock(w.speedBias(k), 9);
  }
  for (int c = 0; c < 2 && !fixed_ext; ++c) {
    ba.AddParameterBlock(w.extrinsic(c), 7, pose_manifold_.get());
    // Online extrinsics start once a prior exists: the first window after an initialization barely constrains
    // them (measured on rendered V1_02: the first solve moved a 1 deg / 2 cm error to 3.5 deg / 45 mm), so
    // they are held at the configured guess there, as VINS-Fusion holds them until the motion excites them.
    if (!prior.usable()) ba.SetParameterBlockConstant(w.extrinsic(c));
  }
  // td is free from the first window on: holding it there until a prior exists (as the extrinsics) cost ATE on the
  // rendered fast flight (td -10 / +15 ms: 0.45 / 0.55 cm free, 0.62 / 0.68 cm held).
  if (cfg_.estimate_td) ba.AddParameterBlock(w.timeOffset(), 1);
  // Gauge: with gravity, roll and pitch are observable; position and yaw (4 DOF) are not. Once a prior exists
  // it carries the earlier estimate of the whole window (as in VINS) and the trust region keeps the solution
  // from wandering along the null space, so nothing is fixed. Before the first marginalization (right after
  // initialization) there is no such anchor: the oldest pose is held constant instead, at the initializer's
  // gravity-aligned estimate.
  if (prior.usable()) {
    ba.AddResidualBlock(own(prior.newFactor()), nullptr, prior.blocks());
  } else {
    ba.SetParameterBlockConstant(w.pose(0));
    if (bias_prior_ && bias_prior_->armed())
      ba.AddResidualBlock(own(bias_prior_->newFactor()), nullptr, w.speedBias(0));
  }
  for (int k = 1; k <= idx; ++k) {
    if (!w.pre(k)) continue;  // every interval keeps its factor: keyframe_policy.h bounds its length
    ba.AddResidualBlock(own(new ImuFactor(w.pre(k).get(), g_w)), nullptr, w.pose(k - 1), w.speedBias(k - 1),
                        w.pose(k), w.speedBias(k));
  }
  if (standstill_) standstill_->addResiduals(&ba, w, idx, &owned);
  const int used = collectLandmarks(fm, idx);
  addVisualFactors(&ba, w);
  timing->num_landmarks = used;
  timing->num_residual_blocks = ba.NumResidualBlocks();
  const double solve_cpu0 = threadCpuMs();
  timing->ba_build_cpu_ms = solve_cpu0 - build_cpu0;
  if (cfg_.ba_solver == BaSolver::kSchur) {
    const bool marginalize = marginalize_oldest && prior.usable();
    if (marginalize) window_solver_.marginalizeAfterSolve({w.pose(0), w.speedBias(0)});
    solveSchur(keyframe, timing);
    if (marginalize) {  // here: the owned factors (prior, IMU) are alive until solve() returns
      const vins_core::Stopwatch sw;
      solved_prior_ = marginalizeSolved();
      timing->marginalization_ms = sw.wallMs();
      timing->marginalization_cpu_ms = sw.cpuMs();
    }
  } else {
    solveCeres(&problem, w, idx, keyframe, timing);
  }
  timing->ba_solve_cpu_ms = threadCpuMs() - solve_cpu0 - timing->marginalization_cpu_ms;  // the prior's, apart
  const double cov_cpu0 = threadCpuMs();
  covariance_ = cfg_.pose_covariance ? newestStateCovariance(problem, w.pose(0), w.pose(idx), w.speedBias(idx))
                                     : StateCovariance();
  timing->covariance_cpu_ms = threadCpuMs() - cov_cpu0;
  for (int u = 0; u < used; ++u) ba_landmarks_[u]->inv_depth = ba_depths_[u];
  // Quaternion blocks stay unit (the manifold keeps them so); guard against drift of the sign convention.
  for (int k = 0; k <= idx; ++k) Eigen::Map<Eigen::Quaterniond>(w.pose(k) + 3).normalize();
}

std::shared_ptr<MarginalizationInfo> LocalBa::marginalizeSolved() {
  WindowSystem* system = window_solver_.linearizedAtSolution();
  if (!system) return nullptr;
  auto info = std::make_shared<MarginalizationInfo>();
  try {
    info->marginalizeSolved(*system);
  } catch (const std::exception&) {
    return nullptr;
  }
  return info;
}

}  // namespace vins_estimator
