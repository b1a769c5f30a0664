// Hover and standstill keep the parallax low, so the second newest frame would be dropped over and over and its
// IMU merged into one ever longer interval (no IMU factor is trusted over seconds). The bound: when dropping
// frame idx - 1 would leave an interval (idx - 2, idx] longer than max_interval_s, the frame is kept as a keyframe
// (the oldest is marginalized instead), so every IMU interval of the window stays within the bound.
#pragma once

#include "vins_estimator/sliding_window.h"

namespace vins_estimator {

// Whether frame idx (just added) must count as a keyframe whatever its parallax.
bool keyframeForcedByInterval(const SlidingWindow& w, int idx, double max_interval_s);

}  // namespace vins_estimator
