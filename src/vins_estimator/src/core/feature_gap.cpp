#include "vins_estimator/feature_gap.h"

namespace vins_estimator {

using vins_core::ImuSample;

bool FeatureGapBridge::bridge(const NavState& newest, int64_t stamp_ns, const std::vector<ImuSample>& imu,
                              bool* started) {
  *started = false;
  if ((stamp_ns - newest.t_ns) * 1e-9 > max_gap_s_) return false;
  if (!active_) {
    active_ = *started = true;
    frames_ = 0;
    imu_.clear();
    prop_.clear();
    prop_.reset(newest);
  }
  ++frames_;
  // Every sample after the newest window frame up to this stamp (the one past it comes again with the next frame).
  for (const auto& s : imu) {
    if (s.t_ns > stamp_ns) break;
    if (s.t_ns <= newest.t_ns || (!imu_.empty() && s.t_ns <= imu_.back().t_ns)) continue;
    imu_.push_back(s);
    prop_.addImu(s.t_ns, s.acc, s.gyr);
  }
  return true;
}

std::vector<ImuSample> FeatureGapBridge::close(const std::vector<ImuSample>& imu) {
  std::vector<ImuSample> all;
  all.swap(imu_);
  for (const auto& s : imu)
    if (all.empty() || s.t_ns > all.back().t_ns) all.push_back(s);
  active_ = false;
  return all;
}

void FeatureGapBridge::clear() {
  active_ = false;
  frames_ = 0;
  imu_.clear();
  prop_.clear();
}

}  // namespace vins_estimator
