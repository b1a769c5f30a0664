// Covariance of the IMU-rate output (issue 12 item 4): one midpoint step of the propagator (propagator.h) carries
// the 15-dim error state of pose_covariance.h forward, P <- F P F^T + G Q G^T, with the noise densities of the
// config (continuous time: the variance of a white-noise integral over dt is density^2 dt).
#pragma once

#include <Eigen/Core>

#include "vins_core/imu_types.h"
#include "vins_estimator/pose_covariance.h"

namespace vins_estimator {

// R0, R1: R_w_b at the start and end of the step; f0, f1: the bias-corrected accelerometer samples (body frame);
// dt [s]. Error state [p theta v b_a b_g] with R_est = Exp(theta) R_true (world frame).
void propagateImuCovariance(StateCovariance* cov, const Eigen::Matrix3d& R0, const Eigen::Matrix3d& R1,
                            const Eigen::Vector3d& f0, const Eigen::Vector3d& f1, double dt,
                            const vins_core::ImuNoise& noise);

}  // namespace vins_estimator
