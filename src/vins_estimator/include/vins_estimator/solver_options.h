// Ceres options of the local BA (paper 3.1): Dogleg (or LM, config), at most max_num_iterations, a wall-time cap,
// the Schur solver that eliminates the inverse depths, one thread. Separate so that tests can check them.
#pragma once

#include <ceres/solver.h>

#include "vins_estimator/estimator_config.h"

namespace vins_estimator {

// Relative cost decrease below which the local BA stops (see solver_options.cpp).
constexpr double kLocalBaFunctionTolerance = 1e-4;

ceres::Solver::Options localBaSolverOptions(const EstimatorConfig& cfg);

}  // namespace vins_estimator
