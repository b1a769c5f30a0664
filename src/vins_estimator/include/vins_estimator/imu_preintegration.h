// IMU preintegration between two window frames (eqs. 21-23, Shen et al. 2015), with midpoint integration,
// covariance propagation, Jacobians with respect to both biases and first-order bias correction.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "vins_core/calibration.h"

namespace vins_estimator {

// State order of the residual, covariance and Jacobian (architecture.md): alpha (0-2), beta (3-5),
// theta (6-8), b_a (9-11), b_g (12-14).
enum ImuStateIndex { kAlpha = 0, kBeta = 3, kTheta = 6, kBa = 9, kBg = 12 };

class ImuPreintegration {
 public:
  // A dt above this marks has_gap (issue 5, bad input).
  static constexpr double kMaxGapSeconds = 0.05;

  // acc0 / gyr0: raw sample at the start frame's stamp; b_a / b_g: linearization biases.
  ImuPreintegration(const Eigen::Vector3d& acc0, const Eigen::Vector3d& gyr0, const Eigen::Vector3d& b_a,
                    const Eigen::Vector3d& b_g, const vins_core::ImuNoise& noise);

  // Integrate one raw sample taken dt seconds after the previous one (midpoint rule).
  // Throws std::invalid_argument if dt is not finite and positive or a sample is not finite.
  void push(double dt, const Eigen::Vector3d& acc, const Eigen::Vector3d& gyr);

  // Re-integrate the buffered samples with new linearization biases (when a bias moves far).
  void repropagate(const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_g);

  // Push every sample of `next` (the preintegration that starts where this one ends): merges the two
  // intervals when the second newest frame is dropped from the window.
  void append(const ImuPreintegration& next);

  // 15-dim residual of eq. 20 with first-order bias correction of alpha, beta, gamma.
  // g_w is W g = [0 0 g]^T (paper 2.3): the accelerometer measures R_w_b^T (a_w + g_w).
  Eigen::Matrix<double, 15, 1> evaluate(const Eigen::Vector3d& p_i, const Eigen::Quaterniond& q_i,
      const Eigen::Vector3d& v_i, const Eigen::Vector3d& ba_i, const Eigen::Vector3d& bg_i,
      const Eigen::Vector3d& p_j, const Eigen::Quaterniond& q_j, const Eigen::Vector3d& v_j,
      const Eigen::Vector3d& ba_j, const Eigen::Vector3d& bg_j, const Eigen::Vector3d& g_w) const;

  // Bias-corrected preintegrated terms (first order, Jacobians at the linearization biases).
  Eigen::Vector3d correctedDeltaP(const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) const;
  Eigen::Vector3d correctedDeltaV(const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) const;
  Eigen::Quaterniond correctedDeltaQ(const Eigen::Vector3d& bg) const;

  // Upper Cholesky factor U of covariance^-1 (U^T U = covariance^-1): the eq. 20 weight.
  Eigen::Matrix<double, 15, 15> sqrtInformation() const;

  double sum_dt = 0.0;
  Eigen::Vector3d delta_p /*alpha*/, delta_v /*beta*/;
  Eigen::Quaterniond delta_q /*gamma*/;
  Eigen::Matrix<double, 15, 15> jacobian, covariance;
  Eigen::Vector3d linearized_ba, linearized_bg;
  bool has_gap = false;  // an IMU gap over 50 ms was integrated

  // Raw samples of the interval: the first one (acc0, gyr0 at the start) and every pushed one.
  Eigen::Vector3d linearized_acc, linearized_gyr;
  std::vector<double> dt_buf;
  std::vector<Eigen::Vector3d> acc_buf, gyr_buf;
  const vins_core::ImuNoise& noise() const { return noise_; }

 private:
  void reset(const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_g);
  void integrate(double dt, const Eigen::Vector3d& acc1, const Eigen::Vector3d& gyr1);

  vins_core::ImuNoise noise_;
  Eigen::Vector3d acc_0_, gyr_0_;            // previous sample (midpoint rule)
};

}  // namespace vins_estimator
