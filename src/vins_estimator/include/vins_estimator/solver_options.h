// Ceres options of the local BA (paper 3.1): Dogleg (or LM, config), at most max_num_iterations, a wall-time cap,
// the Schur solver that eliminates the inverse depths, one thread. Separate so that tests can check them.
#pragma once

#include <ceres/iteration_callback.h>
#include <ceres/solver.h>

#include "vins_estimator/estimator_config.h"

namespace vins_estimator {

// Relative cost decrease below which the local BA stops (see solver_options.cpp).
constexpr double kLocalBaFunctionTolerance = 1e-4;
// Ends the solve after an accepted step that lowered the cost by less than `small_gain` of the cost before it.
// Ceres' own function_tolerance only tells after solving one more step and then throws that step away; when
// the last step already gained this little, the next one (Gauss-Newton converges faster than linearly here)
// gains less still, below function_tolerance, so its linear solve is saved. Stateless, shareable.
class SmallGainStop : public ceres::IterationCallback {
 public:
  explicit SmallGainStop(double small_gain) : small_gain_(small_gain) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override;

 private:
  double small_gain_;
};

// `stop` (may be null) is added as a callback when cfg.ba_small_gain > 0; it must outlive the solve.
ceres::Solver::Options localBaSolverOptions(const EstimatorConfig& cfg, SmallGainStop* stop);

}  // namespace vins_estimator
