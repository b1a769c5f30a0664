// The local BA's hand-written trust-region solver (estimator.ba_solver: schur): the steps of Ceres' trust-region
// minimizer with its Dogleg (traditional) or Levenberg-Marquardt strategy, same constants and stopping rules, on
// WindowSystem's reduced camera system instead of Ceres' generic DENSE_SCHUR path. No Program copy, no block
// sparse Jacobian, buffers kept across updates; the same window gives Ceres' result (window_solver_test).
#pragma once

#include <utility>
#include <vector>

#include <Eigen/Core>
#include <ceres/iteration_callback.h>
#include <ceres/problem.h>

#include "vins_estimator/estimator_config.h"
#include "vins_estimator/window_system.h"

namespace vins_estimator {

struct WindowSolverOptions {
  TrustRegion strategy = TrustRegion::kDogleg;
  int max_num_iterations = 5;
  double max_solver_time_s = 1e9;
  double function_tolerance = 1e-6, parameter_tolerance = 1e-8, gradient_tolerance = 1e-10;  // Ceres' meaning
  ceres::IterationCallback* callback = nullptr;  // called per iteration as Ceres does (may be null)
};
// Options of the local BA from the config: the same as localBaSolverOptions (solver_options.h) gives Ceres.
WindowSolverOptions windowSolverOptions(const EstimatorConfig& cfg, ceres::IterationCallback* stop);

struct WindowSolverSummary {
  bool usable = false;       // the solution was written back (Ceres' IsSolutionUsable)
  bool converged = false;    // a tolerance or the callback ended it
  bool time_capped = false;  // max_solver_time_s ended it
  int iterations = 0;        // steps tried (Ceres: iterations.size() - 1)
  int jacobian_evals = 0;
  double initial_cost = 0, final_cost = 0;
  double setup_ms = 0, linear_solver_ms = 0, residual_ms = 0, jacobian_ms = 0, total_ms = 0;  // wall
};

class WindowSolver {
 public:
  // Solves `problem` in place (as ceres::Solve would), eliminating the 1-dim blocks in `eliminate`.
  void solve(const ceres::Problem& problem, const std::vector<double*>& eliminate, const WindowSolverOptions& opt,
             WindowSolverSummary* summary);
  // The same on a residual list (the local BA's, ba_problem.h): no ceres::Problem needed.
  void solve(const ResidualList& list, const std::vector<double*>& eliminate, const WindowSolverOptions& opt,
             WindowSolverSummary* summary);
  // Before the next solve: the camera blocks whose marginalization follows it (WindowSystem::setMarginalized);
  // empty: none. Cleared by that solve.
  void marginalizeAfterSolve(std::vector<double*> drop) { marg_drop_ = std::move(drop); }
  // After a usable solve that was asked to: the system linearized at its solution (once more only if its last
  // step was accepted without a Jacobian after it), for WindowSystem::marginalSystem; null if not available.
  WindowSystem* linearizedAtSolution();

 private:
  void solveSetUp(const WindowSolverOptions& opt, WindowSolverSummary* sum);  // after system_.setup
  struct Iteration {  // the minimizer's state between steps
    int iteration = 0, invalid_steps = 0;
    double cost = 0.0, cost_change = 0.0, x_norm = 0.0, gradient_max_norm = 0.0;
    bool successful = false, linearized = false, failed = false;
  };
  bool linearize(Iteration* it, WindowSolverSummary* sum);
  bool canContinue(const WindowSolverOptions& opt, Iteration* it, WindowSolverSummary* sum);
  bool takeStep(const WindowSolverOptions& opt, Iteration* it, WindowSolverSummary* sum);
  // The trust-region strategies of Ceres 2.1 (dogleg_strategy.cc, levenberg_marquardt_strategy.cc).
  bool computeStep(TrustRegion strategy, double* linear_ms);
  bool doglegStep(double* linear_ms);
  bool lmStep(double* linear_ms);
  void stepAccepted(TrustRegion strategy, double quality);
  void stepRejected(TrustRegion strategy);
  void stepInvalid(TrustRegion strategy);

  WindowSystem system_;
  std::vector<double*> marg_drop_;
  bool marg_ready_ = false;         // the last solve was usable and marginalizes
  bool solution_linearized_ = false;  // system_'s linearization is at x_
  double t_start_ = 0.0;  // of the solve [ms]
  Eigen::VectorXd x_, candidate_, delta_, y_, reg_;
  // Strategy state, reset per solve.
  double radius_ = 1e4, mu_ = 1e-8, decrease_factor_ = 2.0, alpha_ = 0.0, dogleg_step_norm_ = 0.0;
  bool reuse_ = false;
  Eigen::VectorXd diagonal_, gradient_, gauss_newton_;  // Dogleg: sqrt of the clamped diag(J^T J), scaled g, GN
};

}  // namespace vins_estimator
