// Ceres 2.1's trust-region minimizer re-done on the reduced camera system (window_solver.h). The constants are
// Ceres' defaults (Solver::Options), so both solvers take the same steps.
#include "vins_estimator/window_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "vins_estimator/solver_options.h"

namespace vins_estimator {

namespace {
constexpr double kInitialRadius = 1e4, kMaxRadius = 1e16, kMinRadius = 1e-32;
constexpr double kMinDiagonal = 1e-6, kMaxDiagonal = 1e32;  // min_lm_diagonal, max_lm_diagonal
constexpr double kMinMu = 1e-8, kMaxMu = 1.0, kMuIncrease = 10.0;  // Dogleg's regularization of the GN solve
constexpr double kMinRelativeDecrease = 1e-3;
constexpr int kMaxConsecutiveInvalidSteps = 5;

double nowMs() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

WindowSolverOptions windowSolverOptions(const EstimatorConfig& cfg, ceres::IterationCallback* stop) {
  WindowSolverOptions o;
  o.strategy = cfg.trust_region;
  o.max_num_iterations = cfg.max_num_iterations;
  o.max_solver_time_s = cfg.max_solver_time;
  o.function_tolerance = kLocalBaFunctionTolerance;
  if (cfg.ba_small_gain > 0) o.callback = stop;
  return o;
}

bool WindowSolver::computeStep(TrustRegion strategy, double* linear_ms) {
  return strategy == TrustRegion::kDogleg ? doglegStep(linear_ms) : lmStep(linear_ms);
}

// Traditional dogleg in the space scaled by D = sqrt(diag(J^T J)) (DoglegStrategy::ComputeStep).
bool WindowSolver::doglegStep(double* linear_ms) {
  if (!reuse_) {
    reuse_ = true;
    diagonal_ = system_.diagonal().cwiseMax(kMinDiagonal).cwiseMin(kMaxDiagonal).cwiseSqrt();
    gradient_ = system_.gradient().cwiseQuotient(diagonal_);
    alpha_ = gradient_.squaredNorm() / system_.quadraticForm(gradient_.cwiseQuotient(diagonal_));
    bool solved = false;
    const double t0 = nowMs();
    while (mu_ < kMaxMu) {  // GN step of (J^T J + mu D^2) y = g, mu raised while the solve fails
      reg_ = mu_ * diagonal_.cwiseAbs2();
      if (system_.solve(reg_, &y_)) {
        solved = true;
        break;
      }
      mu_ *= kMuIncrease;
    }
    *linear_ms += nowMs() - t0;
    if (!solved) return false;
    gauss_newton_ = -diagonal_.cwiseProduct(y_);
  }
  const double g_norm = gradient_.norm(), gn_norm = gauss_newton_.norm();
  if (gn_norm <= radius_) {  // the Gauss-Newton step is inside the trust region
    delta_ = gauss_newton_;
    dogleg_step_norm_ = gn_norm;
  } else if (g_norm * alpha_ >= radius_) {  // so is not even the Cauchy point: gradient step to the boundary
    delta_ = -(radius_ / g_norm) * gradient_;
    dogleg_step_norm_ = radius_;
  } else {  // from the Cauchy point a towards the GN point b, to the boundary
    const double b_dot_a = -alpha_ * gradient_.dot(gauss_newton_);
    const double a_sq = std::pow(alpha_ * g_norm, 2.0);
    const double b_minus_a_sq = a_sq - 2 * b_dot_a + std::pow(gn_norm, 2.0);
    const double c = b_dot_a - a_sq;
    const double d = std::sqrt(c * c + b_minus_a_sq * (std::pow(radius_, 2.0) - a_sq));
    const double beta = c <= 0 ? (d - c) / b_minus_a_sq : (radius_ * radius_ - a_sq) / (d + c);
    delta_ = (-alpha_ * (1.0 - beta)) * gradient_ + beta * gauss_newton_;
    dogleg_step_norm_ = delta_.norm();
  }
  delta_.array() /= diagonal_.array();
  return true;
}

// Levenberg-Marquardt: (J^T J + diag(J^T J) / radius) y = g, step -y (LevenbergMarquardtStrategy::ComputeStep).
bool WindowSolver::lmStep(double* linear_ms) {
  if (!reuse_) diagonal_ = system_.diagonal().cwiseMax(kMinDiagonal).cwiseMin(kMaxDiagonal);
  reuse_ = true;
  reg_ = diagonal_ / radius_;
  const double t0 = nowMs();
  const bool ok = system_.solve(reg_, &y_);
  *linear_ms += nowMs() - t0;
  if (!ok) return false;
  delta_ = -y_;
  return true;
}

void WindowSolver::stepAccepted(TrustRegion strategy, double quality) {
  if (strategy == TrustRegion::kDogleg) {
    if (quality > 0.75) radius_ = std::min(kMaxRadius, std::max(radius_, 3.0 * dogleg_step_norm_));
    mu_ = std::max(kMinMu, 2.0 * mu_ / kMuIncrease);
  } else {
    radius_ = std::min(kMaxRadius, radius_ / std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * quality - 1.0, 3)));
    decrease_factor_ = 2.0;
  }
  reuse_ = false;
}

void WindowSolver::stepRejected(TrustRegion strategy) {
  if (strategy == TrustRegion::kDogleg) {
    radius_ *= 0.5;
  } else {
    radius_ /= decrease_factor_;
    decrease_factor_ *= 2.0;
  }
  reuse_ = true;
}

void WindowSolver::stepInvalid(TrustRegion strategy) {
  if (strategy == TrustRegion::kDogleg) {
    mu_ *= kMuIncrease;
    reuse_ = false;
  } else {
    stepRejected(strategy);
  }
}

void WindowSolver::solve(const ceres::Problem& problem, const std::vector<double*>& eliminate,
                         const WindowSolverOptions& opt, WindowSolverSummary* sum) {
  t_start_ = nowMs();
  system_.setup(problem, eliminate);
  solveSetUp(opt, sum);
}

void WindowSolver::solve(const ResidualList& list, const std::vector<double*>& eliminate,
                         const WindowSolverOptions& opt, WindowSolverSummary* sum) {
  t_start_ = nowMs();
  system_.setup(list, eliminate, {});
  solveSetUp(opt, sum);
}

WindowSystem* WindowSolver::linearizedAtSolution() {
  if (!marg_ready_) return nullptr;
  if (!solution_linearized_) {
    double cost = 0.0;
    if (!system_.evaluate(x_, true, &cost)) return nullptr;
    solution_linearized_ = true;
  }
  return &system_;
}

void WindowSolver::solveSetUp(const WindowSolverOptions& opt, WindowSolverSummary* sum) {
  *sum = WindowSolverSummary();
  system_.setMarginalized(marg_drop_);
  marg_drop_.clear();
  marg_ready_ = solution_linearized_ = false;
  system_.readState(&x_);
  radius_ = kInitialRadius;
  mu_ = kMinMu;
  decrease_factor_ = 2.0;
  reuse_ = false;
  sum->setup_ms = nowMs() - t_start_;
  Iteration it;
  if (!linearize(&it, sum)) {
    sum->total_ms = nowMs() - t_start_;
    return;  // Ceres: "Residual and Jacobian evaluation failed", parameters untouched
  }
  sum->initial_cost = it.cost + system_.fixedCost();
  if (it.gradient_max_norm <= opt.gradient_tolerance) sum->converged = true;
  while (!sum->converged && canContinue(opt, &it, sum)) {
    ++it.iteration;
    sum->iterations = it.iteration;
    it.successful = false;
    it.cost_change = 0.0;
    if (!takeStep(opt, &it, sum)) break;
  }
  sum->usable = !it.failed;
  sum->final_cost = it.cost + system_.fixedCost();
  if (sum->usable) system_.writeState(x_);
  // A tolerance stop leaves x_ where the last Jacobian was taken (the step is not taken); an accepted last step
  // does not (linearizedAtSolution() takes it then).
  marg_ready_ = sum->usable && system_.marginalizing();
  solution_linearized_ = it.linearized;
  sum->total_ms = nowMs() - t_start_;
}

// Jacobian at x_ (cost, gradient and its max norm); false if the evaluation fails.
bool WindowSolver::linearize(Iteration* it, WindowSolverSummary* sum) {
  const double t = nowMs();
  const bool ok = system_.evaluate(x_, true, &it->cost);
  sum->jacobian_ms += nowMs() - t;
  if (!ok) return false;
  ++sum->jacobian_evals;
  Eigen::VectorXd projected;
  it->gradient_max_norm = system_.plus(x_, -system_.gradient(), &projected)
                              ? (x_ - projected).lpNorm<Eigen::Infinity>()
                              : std::numeric_limits<double>::infinity();
  it->x_norm = x_.norm();
  it->linearized = true;
  return true;
}

// End of an iteration (Ceres' FinalizeIterationAndCheckIfMinimizerCanContinue): the callback, the time and
// iteration caps, the Jacobian at an accepted step, the gradient and radius tests.
bool WindowSolver::canContinue(const WindowSolverOptions& opt, Iteration* it, WindowSolverSummary* sum) {
  if (opt.callback) {
    ceres::IterationSummary s;
    s.iteration = it->iteration;
    s.step_is_successful = it->successful;
    s.step_is_valid = it->successful;
    s.cost = it->cost + system_.fixedCost();
    s.cost_change = it->cost_change;
    s.trust_region_radius = radius_;
    const ceres::CallbackReturnType ret = (*opt.callback)(s);
    if (ret == ceres::SOLVER_TERMINATE_SUCCESSFULLY) sum->converged = true;
    if (ret == ceres::SOLVER_ABORT) it->failed = true;
    if (ret != ceres::SOLVER_CONTINUE) return false;
  }
  if (nowMs() - t_start_ > 1e3 * opt.max_solver_time_s) {
    sum->time_capped = true;
    return false;
  }
  if (it->iteration >= opt.max_num_iterations) return false;
  // Ceres evaluates the Jacobian right after accepting a step, before the callback and the iteration cap; the
  // same evaluation here, only when another step follows, saves it at the last accepted step (same result).
  if (!it->linearized && !linearize(it, sum)) {
    it->failed = true;
    return false;
  }
  if ((it->successful && it->gradient_max_norm <= opt.gradient_tolerance) || radius_ < kMinRadius) {
    sum->converged = true;
    return false;
  }
  return true;
}

// One trust-region step: computed, tried, accepted or rejected; false when the solve ends.
bool WindowSolver::takeStep(const WindowSolverOptions& opt, Iteration* it, WindowSolverSummary* sum) {
  bool valid = computeStep(opt.strategy, &sum->linear_solver_ms);
  double model_change = 0.0;
  if (valid) {  // model cost change -(J d)^T (r + J d / 2)
    model_change = -(delta_.dot(system_.gradient()) + 0.5 * system_.quadraticForm(delta_));
    valid = model_change > 0.0;
  }
  if (!valid) {
    if (++it->invalid_steps > kMaxConsecutiveInvalidSteps) {
      it->failed = true;
      return false;
    }
    stepInvalid(opt.strategy);
    return true;
  }
  it->invalid_steps = 0;
  const double t = nowMs();
  double candidate_cost = std::numeric_limits<double>::max();
  if (!system_.plus(x_, delta_, &candidate_) || !system_.evaluate(candidate_, false, &candidate_cost))
    candidate_cost = std::numeric_limits<double>::max();
  sum->residual_ms += nowMs() - t;
  // Ceres stops at a tolerance without taking the step and without recording the iteration.
  it->cost_change = it->cost - candidate_cost;
  if ((x_ - candidate_).norm() <= opt.parameter_tolerance * (it->x_norm + opt.parameter_tolerance) ||
      std::fabs(it->cost_change) <= opt.function_tolerance * it->cost) {
    sum->converged = true;
    sum->iterations = it->iteration - 1;
    return false;
  }
  const double quality = it->cost_change / model_change;
  if (quality > kMinRelativeDecrease) {
    x_.swap(candidate_);
    it->x_norm = x_.norm();
    it->cost = candidate_cost;  // the Jacobian there is evaluated once the solve goes on (canContinue)
    it->linearized = false;
    stepAccepted(opt.strategy, quality);
    it->successful = true;
  } else {
    stepRejected(opt.strategy);
  }
  return true;
}

}  // namespace vins_estimator
