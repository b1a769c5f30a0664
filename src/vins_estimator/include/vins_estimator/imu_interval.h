// The IMU between two frames of the window: the raw sample at the newest frame's stamp (where the next interval
// starts) and the preintegration (eqs. 21-23) of (previous stamp, stamp], its last sample interpolated to the stamp.
// Refuses intervals that cannot be integrated: non-finite samples, or a gap that makes the window restart.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "vins_core/imu_types.h"
#include "vins_estimator/estimator_events.h"
#include "vins_estimator/imu_preintegration.h"

namespace vins_estimator {

class ImuIntervalBuffer {
 public:
  // Intervals longer than this make the preintegration meaningless: the window is restarted.
  static constexpr double kMaxIntervalSeconds = 0.5;

  explicit ImuIntervalBuffer(const vins_core::ImuNoise& noise) : noise_(noise) {}

  // First frame of a window: nothing to integrate, only the starting sample at the stamp. False with the reason
  // when the samples are not finite or none gives a start.
  bool open(int64_t stamp_ns, const std::vector<vins_core::ImuSample>& imu, std::string* invalid_reason);
  // Preintegration of (start, stamp] at the biases of the previous frame; null with the reason when the interval
  // cannot be integrated (the start then moves to the stamp when a finite sample gives it). Samples ending before
  // the stamp and gaps over 50 ms are integrated and reported in `events`. max_interval_s: the longest interval
  // taken (kMaxIntervalSeconds; longer while tracking, when a feature gap is bridged).
  std::unique_ptr<ImuPreintegration> integrate(int64_t stamp_ns, const std::vector<vins_core::ImuSample>& imu,
                                               const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_g,
                                               EventLog* events, std::string* invalid_reason,
                                               double max_interval_s = kMaxIntervalSeconds);
  int64_t startStamp() const { return start_.t_ns; }
  const vins_core::ImuSample& startSample() const { return start_; }  // the sample at the newest frame's stamp

  bool hasStart() const { return have_start_; }
  void dropStart() { have_start_ = false; }
  int gaps() const { return gaps_; }  // intervals integrated across an IMU gap

 private:
  vins_core::ImuNoise noise_;
  vins_core::ImuSample start_;  // raw sample at the newest frame's stamp
  bool have_start_ = false;
  int gaps_ = 0;
};

}  // namespace vins_estimator
