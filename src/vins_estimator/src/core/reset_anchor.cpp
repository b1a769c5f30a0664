#include "vins_estimator/reset_anchor.h"

#include "vins_estimator/math_utils.h"

namespace vins_estimator {

void ResetAnchor::start(const NavState& last_good) {
  active_ = true;
  start_ns_ = last_good.t_ns;
  dead_reckon_.clear();
  dead_reckon_.reset(last_good);
}

void ResetAnchor::feed(const std::vector<vins_core::ImuSample>& imu, int64_t stamp_ns) {
  if (!active_ || !dead_reckon_.initialized()) return;
  for (const auto& s : imu) {
    if (s.t_ns > stamp_ns) break;  // the sample past the stamp comes again with the next frame
    if (s.t_ns <= dead_reckon_.state().t_ns) continue;
    if ((s.t_ns - start_ns_) * 1e-9 > kMaxSeconds) break;
    dead_reckon_.addImu(s.t_ns, s.acc, s.gyr);  // non-finite samples are skipped (bridged) by the propagator
  }
}

void ResetAnchor::openWindow() {
  have_window_anchor_ = active_ && dead_reckon_.initialized();
  if (have_window_anchor_) window_anchor_ = dead_reckon_.state();
}

void ResetAnchor::place(const Eigen::Matrix3d& R_w_b0, const Eigen::Vector3d& p_w_b0, Eigen::Matrix3d* R,
                        Eigen::Vector3d* t) {
  *R = Eigen::Matrix3d::Identity();
  *t = Eigen::Vector3d::Zero();
  if (have_window_anchor_) {
    // The yaw of the correction R_old R_new^T, not the difference of the two poses' Euler yaws: the EuRoC body
    // (x up, pitch near -70 deg) is close to the Euler singularity, where a few degrees of tilt between the
    // anchor and the new initialization move each Euler yaw by many (6 deg of roll became 9.7 deg of yaw on a
    // realistic MH_05 render; 0.71 m ATE instead of 0.055 m). The correction itself is near a pure z rotation.
    const Eigen::Matrix3d dR = window_anchor_.q.toRotationMatrix() * R_w_b0.transpose();
    *R = rotationFromYawPitchRoll(Eigen::Vector3d(yawPitchRoll(dR).x(), 0, 0));
    *t = window_anchor_.p - *R * p_w_b0;
  }
  active_ = have_window_anchor_ = false;
}

}  // namespace vins_estimator
