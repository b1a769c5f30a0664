#include "vins_estimator/gauge_anchor.h"

#include <cmath>

#include "vins_estimator/math_utils.h"

namespace vins_estimator {

Eigen::Matrix3d gaugeRotation(const Eigen::Matrix3d& R0_before, const Eigen::Matrix3d& R0,
                              EstimatorConfig::GaugeAnchor mode) {
  using GA = EstimatorConfig::GaugeAnchor;
  if (mode == GA::kNone) return Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d full = R0_before * R0.transpose();
  if (mode == GA::kFullPose) return full;
  // The rotation about the world z axis (gravity) that takes the solved oldest frame back towards its attitude
  // before the solve: the yaw of the small correction itself, not a difference of the frame's Euler yaws (those
  // are ill-conditioned away from level: EuRoC's IMU has its x axis up, at 90 deg "pitch").
  const Eigen::Vector3d x = full.col(0);
  return Eigen::AngleAxisd(std::atan2(x.y() - full(0, 1), x.x() + full(1, 1)), Eigen::Vector3d::UnitZ())
      .toRotationMatrix();
}

Eigen::Matrix3d anchorGauge(SlidingWindow& w, int idx, const Eigen::Vector3d& p0_before, const Eigen::Quaterniond& q0_before,
                 EstimatorConfig::GaugeAnchor mode) {
  if (mode == EstimatorConfig::GaugeAnchor::kNone) return Eigen::Matrix3d::Identity();
  const Eigen::Vector3d p0 = Eigen::Map<const Eigen::Vector3d>(w.pose(0));
  const Eigen::Matrix3d R0 = Eigen::Map<const Eigen::Quaterniond>(w.pose(0) + 3).toRotationMatrix();
  const Eigen::Matrix3d dR = gaugeRotation(q0_before.toRotationMatrix(), R0, mode);
  for (int k = 0; k <= idx; ++k) {
    movePoseBlock(dR, p0, p0_before, w.pose(k));
    moveSpeedBiasBlock(dR, w.speedBias(k));
  }
  return dR;
}

void movePoseBlock(const Eigen::Matrix3d& dR, const Eigen::Vector3d& p_from, const Eigen::Vector3d& p_to, double* pose) {
  Eigen::Map<Eigen::Vector3d> p(pose);
  Eigen::Map<Eigen::Quaterniond> q(pose + 3);
  p = dR * (p - p_from) + p_to;
  q = Eigen::Quaterniond(dR * q.toRotationMatrix()).normalized();
}

void moveSpeedBiasBlock(const Eigen::Matrix3d& dR, double* speed_bias) {
  Eigen::Map<Eigen::Vector3d> v(speed_bias);
  v = dR * v;
}

}  // namespace vins_estimator
