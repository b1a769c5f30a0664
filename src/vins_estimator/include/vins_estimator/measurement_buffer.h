// Thread-safe, ROS-free buffer between the callbacks and the processing thread (DESIGN.md "Threads"): IMU samples
// and feature frames in, (frame, IMU samples covering (previous frame, frame] plus the first sample past it) out,
// in time order. Out-of-order or duplicate frames and IMU samples are dropped and counted.
#pragma once

#include "vins_core/stamp_jump.h"

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <vector>

#include "vins_core/feature_frame.h"
#include "vins_core/imu_types.h"

namespace vins_estimator {

struct Measurement {
  vins_core::FeatureFrame frame;
  // Samples with t in (previous frame stamp, frame stamp], then the first sample after the stamp (if the last
  // one is not exactly at the stamp) so the estimator can interpolate to the frame stamp.
  std::vector<vins_core::ImuSample> imu;
};

// A frame or IMU sample more than kStampBackToleranceS before the previous one (a restarted bag,
// vins_core/stamp_jump.h) is not dropped: what is buffered of the old timeline goes and the new one starts.
class MeasurementBuffer {
 public:
  void addImu(const vins_core::ImuSample& s);
  void addFrame(const vins_core::FeatureFrame& f);
  int64_t clockJumps() const {  // jumps back seen on either stream
    std::lock_guard<std::mutex> lk(mu_);
    return clock_jumps_;
  }

  // Camera-IMU time offset td [ns] (camera stamp + td = IMU time): a frame's interval ends at stamp + td, where
  // the estimator re-stamps it (time_offset.h). Set from the estimate after each update.
  void setTimeOffsetNs(int64_t td_ns);
  // Pops the oldest frame once an IMU sample at or after its stamp + td has arrived. Returns false if none is ready.
  bool tryPop(Measurement* out);
  // Same, waiting up to `timeout`; returns false on timeout or after close().
  bool waitPop(Measurement* out, std::chrono::milliseconds timeout);
  void close();  // wakes the waiting thread for shutdown

  int64_t droppedFrames() const;
  int64_t droppedImu() const;
  size_t pendingFrames() const;

 private:
  bool readyLocked() const;
  void popLocked(Measurement* out);

  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<vins_core::ImuSample> imu_;
  std::deque<vins_core::FeatureFrame> frames_;
  int64_t last_frame_ns_ = INT64_MIN;   // last accepted frame stamp
  int64_t last_imu_ns_ = INT64_MIN;
  int64_t last_popped_frame_ns_ = INT64_MIN;  // on the IMU clock (stamp + td)
  int64_t td_ns_ = 0;
  int64_t dropped_frames_ = 0, dropped_imu_ = 0, clock_jumps_ = 0;
  // IMU this far past a frame that jumped back is of the old timeline.
  static constexpr int64_t kOldTimelineNs = static_cast<int64_t>(vins_core::kStampBackToleranceS * 1e9);
  bool closed_ = false;
};

}  // namespace vins_estimator
