// Gauge of the window after a solve. With gravity, position and yaw (4 DOF) are unobservable: only the prior's
// linearization holds them, and left free they drift from solve to solve (on the real imu_april recording by
// 2.2 deg of yaw over 36 s). The solved window is moved rigidly back onto the oldest frame's pose before the solve:
// its yaw and position (kYawPosition, as VINS-Fusion does; the yaw is the rotation about gravity of the correction,
// well defined at any attitude), or its whole pose (kFullPose). Relative poses,
// velocities in the body frames, biases and inverse depths are unchanged by the move.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "vins_estimator/estimator_config.h"
#include "vins_estimator/sliding_window.h"

namespace vins_estimator {

// The rigid rotation that takes the oldest frame's solved attitude R0 back to R0_before under `mode`.
Eigen::Matrix3d gaugeRotation(const Eigen::Matrix3d& R0_before, const Eigen::Matrix3d& R0,
                              EstimatorConfig::GaugeAnchor mode);

// The move of one pose block (p, q: p -> dR (p - p_from) + p_to, q -> dR q) and of one speed-bias block's velocity
// (v -> dR v); the window's frames and the prior's linearization point (MarginalizationInfo::moveGauge) move alike.
void movePoseBlock(const Eigen::Matrix3d& dR, const Eigen::Vector3d& p_from, const Eigen::Vector3d& p_to, double* pose);
void moveSpeedBiasBlock(const Eigen::Matrix3d& dR, double* speed_bias);

// Applies it to frames 0..idx: p -> dR (p - p0) + p0_before, q -> dR q, v -> dR v. Returns dR.
Eigen::Matrix3d anchorGauge(SlidingWindow& w, int idx, const Eigen::Vector3d& p0_before, const Eigen::Quaterniond& q0_before,
                 EstimatorConfig::GaugeAnchor mode);

}  // namespace vins_estimator
