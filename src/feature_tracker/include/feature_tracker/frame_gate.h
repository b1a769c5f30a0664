// Holds stereo pairs until the ROS shell can track them the way the offline runner does, so that the nodelet
// pipeline and vins_offline give the same trajectory (issue 6): a pair is tracked once the IMU has passed its stamp
// (the eq. 1-3 integration up to the frame is complete) and, once the estimator publishes its bias, once the bias of
// the previously tracked pair has arrived (the offline runner feeds the bias back after every update). A pair held
// longer than max_wait_s is released anyway and counted: a stalled IMU or estimator costs latency. The queue is
// bounded (issue 15): a pair pushed while max_held wait drops the OLDEST one, counted (overflows()), so the
// latency stays bounded when the back end falls behind for longer. And a full queue stops waiting: its oldest pair
// is released at once (counted as late), so that a bias that never comes (the estimator dropped or is behind on
// the previous pair) cannot make every pair age out of the queue before its max_wait, tracking none.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstddef>
#include <deque>
#include <utility>

namespace feature_tracker {

template <class T>
class FrameGate {
 public:
  FrameGate(double max_wait_s, bool wait_for_imu, size_t max_held = SIZE_MAX)
      : max_wait_s_(max_wait_s), wait_for_imu_(wait_for_imu), max_held_(max_held < 1 ? 1 : max_held) {}

  // False when the queue was full and its oldest pair was dropped to make room (stamp in *dropped_ns).
  bool push(int64_t stamp_ns, T item, double now_s, int64_t* dropped_ns = nullptr) {
    bool room = true;
    if (queue_.size() >= max_held_) {
      if (dropped_ns) *dropped_ns = queue_.front().stamp_ns;
      queue_.pop_front();
      ++overflows_;
      room = false;
    }
    queue_.push_back({stamp_ns, now_s, std::move(item)});
    return room;
  }
  void onImu(int64_t t_ns) { last_imu_ns_ = t_ns > last_imu_ns_ ? t_ns : last_imu_ns_; }
  void onBias(int64_t stamp_ns) {
    bias_seen_ = true;
    last_bias_ns_ = stamp_ns > last_bias_ns_ ? stamp_ns : last_bias_ns_;
  }
  void onTracked(int64_t stamp_ns) { last_tracked_ns_ = stamp_ns; }
  // The IMU clock jumped back to t_ns (ImuGate::kClockJumpBack): the IMU and bias stamps seen so far, and the held
  // pairs well after t_ns, are of the old timeline (their IMU will never come). Returns how many pairs went.
  size_t onClockJump(int64_t t_ns, int64_t old_after_ns) {
    last_imu_ns_ = last_bias_ns_ = INT64_MIN;
    last_tracked_ns_ = -1;
    bias_seen_ = false;
    const size_t before = queue_.size();
    const auto old = [&](const Held& h) { return h.stamp_ns > t_ns + old_after_ns; };
    queue_.erase(std::remove_if(queue_.begin(), queue_.end(), old), queue_.end());
    return before - queue_.size();
  }

  // The oldest pair if it may be tracked now (call onTracked() after tracking it, then next() again).
  bool next(double now_s, int64_t* stamp_ns, T* item, bool* timed_out) {
    if (queue_.empty()) return false;
    Held& h = queue_.front();
    const bool imu_ok = !wait_for_imu_ || last_imu_ns_ > h.stamp_ns;
    const bool bias_ok = !bias_seen_ || last_tracked_ns_ < 0 || last_bias_ns_ >= last_tracked_ns_;
    *timed_out = !(imu_ok && bias_ok);
    if (*timed_out && now_s - h.since_s < max_wait_s_ && queue_.size() < max_held_) return false;
    if (*timed_out) ++timeouts_;
    *stamp_ns = h.stamp_ns;
    *item = std::move(h.item);
    queue_.pop_front();
    return true;
  }

  size_t held() const { return queue_.size(); }
  int64_t timeouts() const { return timeouts_; }
  int64_t overflows() const { return overflows_; }  // pairs dropped for a full queue

 private:
  struct Held {
    int64_t stamp_ns;
    double since_s;
    T item;
  };
  double max_wait_s_;
  bool wait_for_imu_;
  size_t max_held_;
  std::deque<Held> queue_;
  int64_t last_imu_ns_ = INT64_MIN, last_bias_ns_ = INT64_MIN, last_tracked_ns_ = -1;
  bool bias_seen_ = false;
  int64_t timeouts_ = 0, overflows_ = 0;
};

}  // namespace feature_tracker
