#include "vins_estimator/gauge_anchor.h"

#include <cmath>

#include "vins_estimator/math_utils.h"

namespace vins_estimator {

Eigen::Matrix3d gaugeRotation(const Eigen::Matrix3d& R0_before, const Eigen::Matrix3d& R0,
                              EstimatorConfig::GaugeAnchor mode) {
  using GA = EstimatorConfig::GaugeAnchor;
  if (mode == GA::kNone) return Eigen::Matrix3d::Identity();
  const Eigen::Vector3d ypr_before = yawPitchRoll(R0_before);
  // Yaw alone is undefined near +-90 deg pitch: there the whole rotation is restored (VINS-Fusion does the same).
  if (mode == GA::kYawPosition && std::abs(std::abs(ypr_before.y()) - M_PI / 2) > 0.2)
    return rotationFromYawPitchRoll(Eigen::Vector3d(ypr_before.x() - yawPitchRoll(R0).x(), 0.0, 0.0));
  return R0_before * R0.transpose();
}

void anchorGauge(SlidingWindow& w, int idx, const Eigen::Vector3d& p0_before, const Eigen::Quaterniond& q0_before,
                 EstimatorConfig::GaugeAnchor mode) {
  if (mode == EstimatorConfig::GaugeAnchor::kNone) return;
  const Eigen::Vector3d p0 = Eigen::Map<const Eigen::Vector3d>(w.pose(0));
  const Eigen::Matrix3d R0 = Eigen::Map<const Eigen::Quaterniond>(w.pose(0) + 3).toRotationMatrix();
  const Eigen::Matrix3d dR = gaugeRotation(q0_before.toRotationMatrix(), R0, mode);
  for (int k = 0; k <= idx; ++k) {
    Eigen::Map<Eigen::Vector3d> p(w.pose(k));
    Eigen::Map<Eigen::Quaterniond> q(w.pose(k) + 3);
    Eigen::Map<Eigen::Vector3d> v(w.speedBias(k));
    p = dR * (p - p0) + p0_before;
    q = Eigen::Quaterniond(dR * q.toRotationMatrix()).normalized();
    v = dR * v;
  }
}

}  // namespace vins_estimator
