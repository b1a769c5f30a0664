// A short loss of features while tracking (target out of view, dark frames, a covered lens; issue 11): up to
// max_feature_gap seconds the window keeps its newest frame, the IMU since that frame's stamp is kept for the
// interval that ends at the next usable frame, and the output is the newest state dead-reckoned with the IMU.
#pragma once

#include <cstdint>
#include <vector>

#include "vins_core/imu_types.h"
#include "vins_estimator/nav_state.h"
#include "vins_estimator/propagator.h"

namespace vins_estimator {

class FeatureGapBridge {
 public:
  FeatureGapBridge(double g_norm, double max_gap_s)
      : max_gap_s_(max_gap_s), prop_(Eigen::Vector3d(0.0, 0.0, g_norm), max_gap_s + 1.0) {}

  // The window's newest state (stamp newest.t_ns) goes unseen at frame `stamp_ns`: false when that exceeds the
  // limit (the caller resets). `started` tells whether this frame opened the gap.
  bool bridge(const NavState& newest, int64_t stamp_ns, const std::vector<vins_core::ImuSample>& imu, bool* started);
  // Features are back: the IMU since the newest window frame, followed by the frame's own samples; ends the gap.
  std::vector<vins_core::ImuSample> close(const std::vector<vins_core::ImuSample>& imu);
  void clear();

  bool active() const { return active_; }
  int frames() const { return frames_; }  // frames of the current gap
  const NavState& state() const { return prop_.state(); }  // dead-reckoned; valid while active()
  double maxGapSeconds() const { return max_gap_s_; }

 private:
  double max_gap_s_;
  bool active_ = false;
  int frames_ = 0;
  std::vector<vins_core::ImuSample> imu_;  // samples after the newest window frame, up to the last gap frame
  ImuPropagator prop_;
};

}  // namespace vins_estimator
