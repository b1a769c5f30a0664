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
  const double t_start = nowMs();
  *sum = WindowSolverSummary();
  system_.setup(problem, eliminate);
  system_.readState(&x_);
  radius_ = kInitialRadius;
  mu_ = kMinMu;
  decrease_factor_ = 2.0;
  reuse_ = false;
  double t = nowMs();
  sum->setup_ms = t - t_start;
  double x_cost = 0.0;
  const bool start_ok = system_.evaluate(x_, true, &x_cost);
  sum->jacobian_ms += nowMs() - t;
  if (!start_ok) {
    sum->total_ms = nowMs() - t_start;
    return;  // Ceres: "Residual and Jacobian evaluation failed", parameters untouched
  }
  sum->jacobian_evals = 1;
  sum->initial_cost = x_cost + system_.fixedCost();
  auto gradientMaxNorm = [this]() {
    Eigen::VectorXd projected;
    if (!system_.plus(x_, -system_.gradient(), &projected)) return std::numeric_limits<double>::infinity();
    return (x_ - projected).lpNorm<Eigen::Infinity>();
  };
  double x_norm = x_.norm(), gradient_max_norm = gradientMaxNorm();
  bool failed = false, successful = false, linearized = true;
  double cost_change = 0.0;
  int invalid_steps = 0;
  if (gradient_max_norm <= opt.gradient_tolerance) sum->converged = true;
  for (int iteration = 0; !sum->converged;) {
    // End of an iteration (Ceres' FinalizeIterationAndCheckIfMinimizerCanContinue).
    if (opt.callback) {
      ceres::IterationSummary it;
      it.iteration = iteration;
      it.step_is_successful = successful;
      it.step_is_valid = successful;
      it.cost = x_cost + system_.fixedCost();
      it.cost_change = cost_change;
      it.trust_region_radius = radius_;
      const ceres::CallbackReturnType ret = (*opt.callback)(it);
      if (ret == ceres::SOLVER_TERMINATE_SUCCESSFULLY) sum->converged = true;
      if (ret == ceres::SOLVER_ABORT) failed = true;
      if (ret != ceres::SOLVER_CONTINUE) break;
    }
    if (nowMs() - t_start > 1e3 * opt.max_solver_time_s) {
      sum->time_capped = true;
      break;
    }
    if (iteration >= opt.max_num_iterations) break;
    // Ceres evaluates the Jacobian right after accepting a step, before the callback and the iteration cap; the
    // same evaluation here, only when another step follows, saves it at the last accepted step (same result).
    if (!linearized) {
      t = nowMs();
      const bool ok = system_.evaluate(x_, true, &x_cost);
      sum->jacobian_ms += nowMs() - t;
      if (!ok) {
        failed = true;
        break;
      }
      ++sum->jacobian_evals;
      gradient_max_norm = gradientMaxNorm();
      linearized = true;
    }
    if (successful && gradient_max_norm <= opt.gradient_tolerance) {
      sum->converged = true;
      break;
    }
    if (radius_ < kMinRadius) {
      sum->converged = true;
      break;
    }
    ++iteration;
    sum->iterations = iteration;
    successful = false;
    cost_change = 0.0;
    bool valid = computeStep(opt.strategy, &sum->linear_solver_ms);
    double model_change = 0.0;
    if (valid) {  // model cost change -(J d)^T (r + J d / 2)
      model_change = -(delta_.dot(system_.gradient()) + 0.5 * system_.quadraticForm(delta_));
      valid = model_change > 0.0;
    }
    if (!valid) {
      if (++invalid_steps > kMaxConsecutiveInvalidSteps) {
        failed = true;
        break;
      }
      stepInvalid(opt.strategy);
      continue;
    }
    invalid_steps = 0;
    t = nowMs();
    double candidate_cost = std::numeric_limits<double>::max();
    if (!system_.plus(x_, delta_, &candidate_) || !system_.evaluate(candidate_, false, &candidate_cost))
      candidate_cost = std::numeric_limits<double>::max();
    sum->residual_ms += nowMs() - t;
    // Ceres stops at a tolerance without taking the step and without recording the iteration.
    cost_change = x_cost - candidate_cost;
    if ((x_ - candidate_).norm() <= opt.parameter_tolerance * (x_norm + opt.parameter_tolerance) ||
        std::fabs(cost_change) <= opt.function_tolerance * x_cost) {
      sum->converged = true;
      sum->iterations = iteration - 1;
      break;
    }
    const double quality = cost_change / model_change;
    if (quality > kMinRelativeDecrease) {
      x_.swap(candidate_);
      x_norm = x_.norm();
      x_cost = candidate_cost;  // the Jacobian there is evaluated once the solve goes on (above)
      linearized = false;
      stepAccepted(opt.strategy, quality);
      successful = true;
    } else {
      stepRejected(opt.strategy);
    }
  }
  sum->usable = !failed;
  sum->final_cost = x_cost + system_.fixedCost();
  if (sum->usable) system_.writeState(x_);
  sum->total_ms = nowMs() - t_start;
}

}  // namespace vins_estimator
