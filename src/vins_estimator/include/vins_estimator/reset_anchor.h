// Continuity across a reset: the last good state is dead-reckoned with the IMU (for at most kMaxSeconds) and the
// re-initialized window's first frame is placed on it by a yaw rotation and a translation (gravity fixes roll and
// pitch), so the output does not teleport.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "vins_core/imu_types.h"
#include "vins_estimator/nav_state.h"
#include "vins_estimator/propagator.h"

namespace vins_estimator {

class ResetAnchor {
 public:
  // Position error of dead reckoning grows with t^2: not for long.
  static constexpr double kMaxSeconds = 3.0;

  explicit ResetAnchor(double g_norm) : dead_reckon_(Eigen::Vector3d(0.0, 0.0, g_norm)) {}

  // At a reset: the last good state starts the dead reckoning.
  void start(const NavState& last_good);
  // IMU samples up to the frame stamp (the sample past it comes again with the next frame).
  void feed(const std::vector<vins_core::ImuSample>& imu, int64_t stamp_ns);
  // First frame of a new window: the dead-reckoned state (if any) becomes the anchor of that window.
  void openWindow();
  // The map x -> R x + t of the initializer's world that puts its first pose (R_w_b0, p_w_b0) on the anchor:
  // identity without an anchor. Then the anchor is used up.
  void place(const Eigen::Matrix3d& R_w_b0, const Eigen::Vector3d& p_w_b0, Eigen::Matrix3d* R, Eigen::Vector3d* t);

 private:
  bool active_ = false;  // a reset left a state to carry forward
  int64_t start_ns_ = 0;
  ImuPropagator dead_reckon_;
  NavState window_anchor_;  // dead-reckoned state at the first frame of the current window
  bool have_window_anchor_ = false;
};

}  // namespace vins_estimator
