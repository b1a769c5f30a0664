#include "vins_estimator/measurement_buffer.h"

#include <algorithm>
#include <sstream>

#include "vins_core/stamp_jump.h"

namespace vins_estimator {

int64_t steadyNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

void MeasurementBuffer::setLimits(const BufferLimits& limits) {
  std::lock_guard<std::mutex> lk(mu_);
  limits_ = limits;
}

void MeasurementBuffer::restartImuTimelineLocked(int64_t hole_end_ns) {
  imu_.clear();
  imu_arrivals_.clear();
  last_popped_frame_ns_ = INT64_MIN;
  hole_end_ns_ = hole_end_ns;
  imu_out_ = false;
}

void MeasurementBuffer::addImu(const vins_core::ImuSample& s, int64_t arrival_ns) {
  bool ready = false;
  {
    std::lock_guard<std::mutex> lk(mu_);
    if (vins_core::classifyStampJump(last_imu_ns_, s.t_ns, 1e9) == vins_core::StampJump::kBack) {
      restartImuTimelineLocked(INT64_MIN);  // a restarted bag: the buffered samples are of the old timeline
      last_imu_ns_ = INT64_MIN;
      ++clock_jumps_;
    }
    if (s.t_ns <= last_imu_ns_) {
      ++dropped_imu_;
      return;
    }
    // A sample after a hole longer than imu_timeout (declared by a frame or not): the IMU is back.
    if (last_imu_ns_ != INT64_MIN && (imu_out_ || s.t_ns - last_imu_ns_ > limits_.imu_timeout_ns))
      imuReturnedLocked(s.t_ns);
    last_imu_ns_ = s.t_ns;
    if (imu_.size() >= limits_.max_imu) {  // memory limit: the oldest sample goes (header comment)
      imu_.pop_front();
      ++dropped_imu_;
      if (!imu_overflowing_) {
        std::ostringstream r;
        r << "IMU buffer full (" << limits_.max_imu << " samples without a frame to take them): oldest samples "
          << "dropped (" << dropped_imu_ << " IMU samples dropped so far)";
        events_.add(s.t_ns, "imu_overflow", r.str());
      }
      imu_overflowing_ = true;
    }
    imu_.push_back(s);
    imu_arrivals_.add(s.t_ns, arrival_ns);
    ready = readyLocked();
  }
  // Only a completed measurement wakes the consumer: a wake-up per IMU sample (200 Hz) found nothing to pop
  // almost every time, and each cost a context switch (waitPop's timeout still drains the events).
  if (ready) cv_.notify_one();
}

size_t MeasurementBuffer::dropWaitingLocked(int64_t after_ns, int64_t before_ns) {
  size_t n = 0;
  for (auto it = frames_.begin(); it != frames_.end();) {
    const int64_t t = it->frame.stamp_ns + td_ns_;
    if (t > after_ns && t < before_ns) {
      it = frames_.erase(it);
      ++n;
    } else {
      ++it;
    }
  }
  dropped_frames_ += static_cast<int64_t>(n);
  outage_frames_ += static_cast<int64_t>(n);
  return n;
}

void MeasurementBuffer::imuReturnedLocked(int64_t t_ns) {
  if (!imu_out_) ++imu_outages_;  // a hole seen only now (no frame arrived inside it)
  const size_t n = dropWaitingLocked(INT64_MIN, t_ns);  // inside the hole: no IMU start for them
  std::ostringstream r;
  r << "IMU back after " << (t_ns - last_imu_ns_) * 1e-9 << " s without samples (" << last_imu_ns_ << " ns to "
    << t_ns << " ns): frames inside the hole are dropped (" << n << " waiting, " << outage_frames_
    << " in IMU outages so far); the estimator resets";
  events_.add(t_ns, "imu_outage_end", r.str());
  restartImuTimelineLocked(t_ns);  // the samples before the hole serve no frame: the next opens a new window
  imu_restart_ = last_frame_ns_ != INT64_MIN;
}

bool MeasurementBuffer::imuOutageLocked(const vins_core::FeatureFrame& f) {
  const int64_t t = f.stamp_ns + td_ns_;
  if (hole_end_ns_ != INT64_MIN && t < hole_end_ns_) {  // a late frame from inside the last hole
    ++dropped_frames_;
    ++outage_frames_;
    return true;
  }
  if (last_imu_ns_ == INT64_MIN) return false;  // no IMU yet (start-up): frames wait, within max_frames
  if (!imu_out_ && t - last_imu_ns_ > limits_.imu_timeout_ns) {
    imu_out_ = true;
    ++imu_outages_;
    // Waiting frames past the last sample cannot be completed either: the IMU can only return after a hole.
    const size_t n = dropWaitingLocked(last_imu_ns_, INT64_MAX);
    std::ostringstream r;
    r << "no IMU for " << (t - last_imu_ns_) * 1e-9 << " s (last sample at " << last_imu_ns_ << " ns; > imu_timeout "
      << limits_.imu_timeout_ns * 1e-9 << " s): frames dropped until it returns (" << n << " waiting frames dropped)";
    events_.add(f.stamp_ns, "imu_outage", r.str());
  }
  if (!imu_out_) return false;
  ++dropped_frames_;
  ++outage_frames_;
  return true;
}

void MeasurementBuffer::addFrame(const vins_core::FeatureFrame& f, int64_t arrival_ns) {
  bool ready = false;
  {
    std::lock_guard<std::mutex> lk(mu_);
    if (vins_core::classifyStampJump(last_frame_ns_, f.stamp_ns, 1e9) == vins_core::StampJump::kBack) {
      // Frames and IMU samples of the old timeline go; new-clock IMU already buffered (it jumped first) stays.
      frames_.clear();
      while (!imu_.empty() && imu_.back().t_ns > f.stamp_ns + kOldTimelineNs) imu_.pop_back();
      last_frame_ns_ = last_popped_frame_ns_ = hole_end_ns_ = INT64_MIN;
      ++clock_jumps_;
    }
    if (f.stamp_ns <= last_frame_ns_) {  // duplicate or out of order
      ++dropped_frames_;
      return;
    }
    last_frame_ns_ = f.stamp_ns;
    if (imuOutageLocked(f)) return;
    if (frames_.size() >= limits_.max_frames) {  // the back end fell behind: the oldest waiting frame goes
      const int64_t oldest = frames_.front().frame.stamp_ns;
      frames_.pop_front();
      ++dropped_frames_;
      ++overflow_frames_;
      std::ostringstream r;
      r << "frame queue full (" << limits_.max_frames << " frames waiting for the back end): dropped the oldest, at "
        << oldest << " ns (" << overflow_frames_ << " dropped for a full queue so far)";
      events_.add(oldest, "queue_overflow", r.str());
    }
    int64_t capture_ns = arrival_ns;  // the IMU may have reached the stamp earlier (stream_clock.h)
    int64_t imu_at = 0;
    if (imu_arrivals_.arrivalAt(f.stamp_ns + td_ns_, &imu_at)) capture_ns = std::min(capture_ns, imu_at);
    frames_.push_back({f, arrival_ns, capture_ns});
    max_pending_ = std::max(max_pending_, frames_.size());
    ready = readyLocked();
  }
  if (ready) cv_.notify_one();
}

void MeasurementBuffer::setTimeOffsetNs(int64_t td_ns) {
  bool ready = false;
  {
    std::lock_guard<std::mutex> lk(mu_);
    td_ns_ = td_ns;
    ready = readyLocked();
  }
  if (ready) cv_.notify_one();
}

bool MeasurementBuffer::readyLocked() const {
  return !frames_.empty() && !imu_.empty() && imu_.back().t_ns >= frames_.front().frame.stamp_ns + td_ns_;
}

void MeasurementBuffer::popLocked(Measurement* out) {
  out->frame = std::move(frames_.front().frame);
  out->arrival_ns = frames_.front().arrival_ns;
  out->capture_ns = frames_.front().capture_ns;
  frames_.pop_front();
  out->imu_restart = imu_restart_;
  imu_restart_ = imu_overflowing_ = false;
  const int64_t t = out->frame.stamp_ns + td_ns_;  // the frame's time on the IMU clock
  out->imu.clear();
  // Samples at or before the previous frame were consumed by it (or predate the first frame).
  while (!imu_.empty() && imu_.front().t_ns <= last_popped_frame_ns_) imu_.pop_front();
  while (!imu_.empty() && imu_.front().t_ns <= t) {
    out->imu.push_back(imu_.front());
    imu_.pop_front();
  }
  // The first sample past the stamp stays buffered (the next interval starts with it) and is copied for
  // interpolation.
  if (!imu_.empty() && (out->imu.empty() || out->imu.back().t_ns < t)) out->imu.push_back(imu_.front());
  last_popped_frame_ns_ = t;
}

bool MeasurementBuffer::tryPop(Measurement* out) {
  std::lock_guard<std::mutex> lk(mu_);
  if (!readyLocked()) return false;
  popLocked(out);
  return true;
}

bool MeasurementBuffer::waitPop(Measurement* out, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lk(mu_);
  if (!cv_.wait_for(lk, timeout, [this] { return closed_ || readyLocked(); })) return false;
  if (closed_ && !readyLocked()) return false;
  popLocked(out);
  return true;
}

void MeasurementBuffer::close() {
  {
    std::lock_guard<std::mutex> lk(mu_);
    closed_ = true;
  }
  cv_.notify_all();
}

std::vector<EstimatorEvent> MeasurementBuffer::takeEvents() {
  std::lock_guard<std::mutex> lk(mu_);
  return events_.take();
}

#define VINS_LOCKED_GETTER(type, name, expr) \
  type MeasurementBuffer::name() const {     \
    std::lock_guard<std::mutex> lk(mu_);     \
    return expr;                             \
  }
VINS_LOCKED_GETTER(int64_t, droppedFrames, dropped_frames_)
VINS_LOCKED_GETTER(int64_t, droppedImu, dropped_imu_)
VINS_LOCKED_GETTER(int64_t, overflowFrames, overflow_frames_)
VINS_LOCKED_GETTER(int64_t, outageFrames, outage_frames_)
VINS_LOCKED_GETTER(int64_t, imuOutages, imu_outages_)
VINS_LOCKED_GETTER(bool, imuOut, imu_out_)
VINS_LOCKED_GETTER(size_t, pendingFrames, frames_.size())
VINS_LOCKED_GETTER(size_t, pendingImu, imu_.size())
VINS_LOCKED_GETTER(size_t, maxPendingFrames, max_pending_)
#undef VINS_LOCKED_GETTER

}  // namespace vins_estimator
