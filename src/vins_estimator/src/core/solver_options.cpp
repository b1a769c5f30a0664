#include "vins_estimator/solver_options.h"

namespace vins_estimator {

ceres::CallbackReturnType SmallGainStop::operator()(const ceres::IterationSummary& s) {
  // Iteration 0 is the start point (no step); cost is the cost after the step, cost_change what it gained.
  if (s.iteration == 0 || !s.step_is_successful) return ceres::SOLVER_CONTINUE;
  const double before = s.cost + s.cost_change;
  return s.cost_change < small_gain_ * before ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
}

ceres::Solver::Options localBaSolverOptions(const EstimatorConfig& cfg, SmallGainStop* stop) {
  ceres::Solver::Options opt;
  // The window's poses and speed-biases form the small reduced camera system (about 165 columns): dense.
  opt.linear_solver_type = ceres::DENSE_SCHUR;
  opt.trust_region_strategy_type =
      cfg.trust_region == TrustRegion::kDogleg ? ceres::DOGLEG : ceres::LEVENBERG_MARQUARDT;
  opt.max_num_iterations = cfg.max_num_iterations;
  opt.max_solver_time_in_seconds = cfg.max_solver_time;
  // Stop once an iteration lowers the cost by less than 1e-4 of itself (Ceres default 1e-6). The cost is a sum of
  // ~4000 squared residuals whose own noise is ~sqrt(2 / 4000) = 2 % of it, so the later steps only move within
  // the noise; the next update restarts from this estimate anyway. Halves the iterations (3.5 -> 1.9 mean in
  // `vins-tools bench backend`) with the same or lower ATE (docs/benchmarks.md, "Back end").
  opt.function_tolerance = kLocalBaFunctionTolerance;
  // Stop after a step that gained less than cfg.ba_small_gain (3e-3) of the cost: saves the linear solve whose
  // step function_tolerance would throw away. Same accuracy over six noise seeds of the benchmark, 2 ms less
  // per update (docs/benchmarks.md, "Back end").
  if (stop && cfg.ba_small_gain > 0) opt.callbacks.push_back(stop);
  // No column scaling of the Jacobian (Ceres computes and applies it at every evaluation): the Gauss-Newton step
  // lies inside Dogleg's trust region here, where scaling does not change it. Same estimate to the 0.1 mm over
  // six benchmark seeds, ~4 % less time (docs/benchmarks.md, "Back end").
  opt.jacobi_scaling = false;
  opt.num_threads = 1;  // one core (DESIGN.md: one processing thread)
  opt.minimizer_progress_to_stdout = false;
  opt.logging_type = ceres::SILENT;
  return opt;
}

}  // namespace vins_estimator
