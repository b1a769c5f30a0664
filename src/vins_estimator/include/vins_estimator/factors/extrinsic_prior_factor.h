// Prior on a camera's extrinsic T_b_c at the configured guess, entered once into the window's first marginalization
// prior when estimate_extrinsic is on (window_prior.cpp), like OpenVINS' initial covariance of its calibration
// states. Without it the extrinsics are free from the first prior on while a one-second window barely constrains
// them: measured on the rendered V1_02 flight, a run started from the TRUE extrinsics moved the cameras' translation
// by up to 20 cm during the 2 s after the first prior, and its ATE stayed 1.4x that of the extrinsics held.
#pragma once

#include <Eigen/Core>
#include <ceres/sized_cost_function.h>

namespace vins_estimator {

// r = W Minus(T, T0) on the 7-dim extrinsic block (p, q xyzw): [(p - p0) / sigma_t; delta / (sigma_r / 2)] with
// delta = Log(q q0^-1) / 2 as EigenQuaternionManifold defines Minus (half the rotation vector).
class ExtrinsicPriorFactor : public ceres::SizedCostFunction<6, 7> {
 public:
  ExtrinsicPriorFactor(const double* T0, double sigma_trans_m, double sigma_rot_rad);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  double T0_[7];
  Eigen::Matrix<double, 6, 1> w_;  // per-residual weights
};

}  // namespace vins_estimator
