// Thread-safe, ROS-free buffer between the callbacks and the processing thread (DESIGN.md "Threads"): IMU samples
// and feature frames in, (frame, IMU samples covering (previous frame, frame] plus the first sample past it) out,
// in time order. Out-of-order or duplicate frames and IMU samples are dropped and counted.
//
// Fault policy (issue 15), each case counted and reported as an event (takeEvents(), for events.jsonl):
// - Bounded frame queue: a frame arriving when max_frames are waiting (the back end fell behind) drops the OLDEST
//   waiting frame ("queue_overflow"); its IMU stays, so the next frame's interval simply covers both. Latency is
//   then bounded by max_frames frame periods plus one solve instead of growing without limit.
// - IMU samples are never dropped for lag; max_imu is only a memory limit far above normal use (it is reached in
//   a camera outage longer than max_imu / rate, when the oldest samples can no longer serve any interval anyway:
//   the estimator resets after max_feature_gap) ("imu_overflow", once per episode).
// - IMU outage: a frame more than imu_timeout after the last IMU sample (on the IMU clock) can never get its
//   interval: it and every frame until the IMU returns are dropped ("imu_outage"), instead of waiting forever.
//   When the IMU returns, frames inside the hole go too, and the next frame handed out is marked imu_restart so
//   the estimator resets and re-initializes (Estimator::process) ("imu_outage_end").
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
#include "vins_estimator/estimator_config.h"
#include "vins_estimator/estimator_events.h"
#include "vins_estimator/stream_clock.h"

namespace vins_estimator {

struct Measurement {
  vins_core::FeatureFrame frame;
  // Samples with t in (previous frame stamp, frame stamp], then the first sample after the stamp (if the last
  // one is not exactly at the stamp) so the estimator can interpolate to the frame stamp.
  std::vector<vins_core::ImuSample> imu;
  bool imu_restart = false;  // first frame after an IMU outage: the estimator resets before taking it
  int64_t arrival_ns = 0;    // steady clock when the frame was added (latency: arrival to odometry publish)
  // Steady clock when the frame's instant became observable (stream_clock.h): the arrival of the first IMU sample
  // at or past stamp + td, or arrival_ns if earlier. Publish minus this is the frame-stamp latency.
  int64_t capture_ns = 0;
};

// Bounds and the IMU timeout of MeasurementBuffer (config keys estimator.max_queued_frames, max_queued_imu,
// imu_timeout). The defaults leave the buffer unbounded, as before.
struct BufferLimits {
  size_t max_frames = SIZE_MAX;   // waiting frames; one more drops the oldest
  size_t max_imu = SIZE_MAX;      // buffered IMU samples (memory limit only)
  int64_t imu_timeout_ns = INT64_MAX;  // a frame this far past the last IMU sample declares an IMU outage
};

// The limits of the config's keys.
inline BufferLimits bufferLimits(const EstimatorConfig& c) {
  BufferLimits l;
  l.max_frames = static_cast<size_t>(c.max_queued_frames);
  l.max_imu = static_cast<size_t>(c.max_queued_imu);
  l.imu_timeout_ns = static_cast<int64_t>(c.imu_timeout * 1e9);
  return l;
}

// Steady-clock time [ns] (Measurement::arrival_ns).
int64_t steadyNowNs();

// A frame or IMU sample more than kStampBackToleranceS before the previous one (a restarted bag,
// vins_core/stamp_jump.h) is not dropped: what is buffered of the old timeline goes and the new one starts.
class MeasurementBuffer {
 public:
  void setLimits(const BufferLimits& limits);
  // arrival_ns: when the sample arrived (steady clock; default now), for the frames' capture time.
  void addImu(const vins_core::ImuSample& s, int64_t arrival_ns = steadyNowNs());
  // arrival_ns: when the frame entered the pipeline (steady clock; default now), handed back in Measurement.
  void addFrame(const vins_core::FeatureFrame& f, int64_t arrival_ns = steadyNowNs());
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

  int64_t droppedFrames() const;  // out of order, duplicates, queue overflow and IMU outages
  int64_t droppedImu() const;     // out of order, duplicates and the memory limit
  int64_t overflowFrames() const; // of droppedFrames(): the oldest frame dropped for a full queue
  int64_t outageFrames() const;   // of droppedFrames(): no IMU for their interval
  int64_t imuOutages() const;     // outages declared (a frame past imu_timeout) or seen (a sample after a hole)
  bool imuOut() const;            // an outage is going on
  size_t pendingFrames() const;
  size_t pendingImu() const;
  size_t maxPendingFrames() const;  // the most frames ever waiting
  // Overflow and outage events since the last call, in the order they happened.
  std::vector<EstimatorEvent> takeEvents();

 private:
  bool readyLocked() const;
  void popLocked(Measurement* out);
  size_t dropWaitingLocked(int64_t after_ns, int64_t before_ns);  // frames with stamp + td in (after, before)
  bool imuOutageLocked(const vins_core::FeatureFrame& f);  // true: the frame is dropped (outage)
  void imuReturnedLocked(int64_t t_ns);
  // The buffered IMU serves no frame any more (a clock jump or an outage): start a new IMU timeline.
  void restartImuTimelineLocked(int64_t hole_end_ns);

  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<vins_core::ImuSample> imu_;
  StreamClock imu_arrivals_;
  struct Queued {
    vins_core::FeatureFrame frame;
    int64_t arrival_ns, capture_ns;
  };
  std::deque<Queued> frames_;
  int64_t hole_end_ns_ = INT64_MIN;  // first IMU sample after the last outage: earlier frames have no interval
  BufferLimits limits_;
  EventLog events_;
  bool imu_out_ = false, imu_restart_ = false, imu_overflowing_ = false;
  int64_t overflow_frames_ = 0, outage_frames_ = 0, imu_outages_ = 0;
  size_t max_pending_ = 0;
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
