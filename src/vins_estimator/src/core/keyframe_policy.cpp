#include "vins_estimator/keyframe_policy.h"

namespace vins_estimator {

bool keyframeForcedByInterval(const SlidingWindow& w, int idx, double max_interval_s) {
  if (idx < 2) return false;
  return (w.stamp(idx) - w.stamp(idx - 2)) * 1e-9 > max_interval_s;
}

}  // namespace vins_estimator
