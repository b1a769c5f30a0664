// The robust rescaling of a residual block under a loss (eq. 19), exactly as Ceres' Corrector applies it, so that
// the marginalization prior and the hand-written window solver see the system ceres::Solve sees.
#pragma once

#include <cmath>

#include <ceres/loss_function.h>

namespace vins_estimator {

struct RobustCorrector {
  // loss may be null (no rescaling); sq_norm = |r|^2 of the block's raw residuals.
  RobustCorrector(const ceres::LossFunction* loss, double sq_norm) : rho0(sq_norm) {
    if (!loss) return;
    double rho[3];
    loss->Evaluate(sq_norm, rho);
    rho0 = rho[0];
    sqrt_rho1 = std::sqrt(rho[1]);
    residual_scaling = sqrt_rho1;
    if (sq_norm != 0.0 && rho[2] > 0.0) {  // Triggs' correction of the second-order term
      const double alpha = 1.0 - std::sqrt(1.0 + 2.0 * sq_norm * rho[2] / rho[1]);
      residual_scaling = sqrt_rho1 / (1.0 - alpha);
      alpha_sq_norm = alpha / sq_norm;
    }
  }
  // J: rows = the raw residuals r (before correctResiduals), any columns.
  template <class R, class J>
  void correctJacobian(const R& r, J& jac) const {
    if (alpha_sq_norm == 0.0) {
      jac *= sqrt_rho1;
    } else {
      jac = sqrt_rho1 * (jac - alpha_sq_norm * r * (r.transpose() * jac));
    }
  }
  template <class R>
  void correctResiduals(R& r) const { r *= residual_scaling; }

  double rho0;  // rho(|r|^2): the block's cost is rho0 / 2
  double sqrt_rho1 = 1.0, residual_scaling = 1.0, alpha_sq_norm = 0.0;
};

}  // namespace vins_estimator
