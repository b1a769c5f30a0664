#include "vins_estimator/measurement_buffer.h"

#include "vins_core/stamp_jump.h"

namespace vins_estimator {

void MeasurementBuffer::addImu(const vins_core::ImuSample& s) {
  {
    std::lock_guard<std::mutex> lk(mu_);
    if (vins_core::classifyStampJump(last_imu_ns_, s.t_ns, 1e9) == vins_core::StampJump::kBack) {
      imu_.clear();  // a restarted bag: the buffered samples are of the old timeline
      last_imu_ns_ = INT64_MIN;
      last_popped_frame_ns_ = INT64_MIN;
      ++clock_jumps_;
    }
    if (s.t_ns <= last_imu_ns_) {
      ++dropped_imu_;
      return;
    }
    last_imu_ns_ = s.t_ns;
    imu_.push_back(s);
  }
  cv_.notify_one();
}

void MeasurementBuffer::addFrame(const vins_core::FeatureFrame& f) {
  {
    std::lock_guard<std::mutex> lk(mu_);
    if (vins_core::classifyStampJump(last_frame_ns_, f.stamp_ns, 1e9) == vins_core::StampJump::kBack) {
      // Frames and IMU samples of the old timeline go; new-clock IMU already buffered (it jumped first) stays.
      frames_.clear();
      while (!imu_.empty() && imu_.back().t_ns > f.stamp_ns + kOldTimelineNs) imu_.pop_back();
      last_frame_ns_ = last_popped_frame_ns_ = INT64_MIN;
      ++clock_jumps_;
    }
    if (f.stamp_ns <= last_frame_ns_) {  // duplicate or out of order
      ++dropped_frames_;
      return;
    }
    last_frame_ns_ = f.stamp_ns;
    frames_.push_back(f);
  }
  cv_.notify_one();
}

void MeasurementBuffer::setTimeOffsetNs(int64_t td_ns) {
  {
    std::lock_guard<std::mutex> lk(mu_);
    td_ns_ = td_ns;
  }
  cv_.notify_one();
}

bool MeasurementBuffer::readyLocked() const {
  return !frames_.empty() && !imu_.empty() && imu_.back().t_ns >= frames_.front().stamp_ns + td_ns_;
}

void MeasurementBuffer::popLocked(Measurement* out) {
  out->frame = std::move(frames_.front());
  frames_.pop_front();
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

int64_t MeasurementBuffer::droppedFrames() const {
  std::lock_guard<std::mutex> lk(mu_);
  return dropped_frames_;
}
int64_t MeasurementBuffer::droppedImu() const {
  std::lock_guard<std::mutex> lk(mu_);
  return dropped_imu_;
}
size_t MeasurementBuffer::pendingFrames() const {
  std::lock_guard<std::mutex> lk(mu_);
  return frames_.size();
}

}  // namespace vins_estimator
