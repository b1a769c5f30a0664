// The "bad input" decisions of the front end's ROS shell, without ROS (issue 4): stereo
// pairing by stamp, IMU sample checks and the no-IMU warning. Each skip is counted and described by a message
// naming the topic, so the shell only logs what these return and a gtest can feed each bad input.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <deque>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "vins_core/stamp_jump.h"

namespace feature_tracker {

// Pairs left (stream 0) and right (stream 1) images whose stamps differ by at most the tolerance. Images of one
// stream must arrive in stamp order; an image not after its stream's previous one is dropped as out of order,
// unless it is more than kStampBackToleranceS before it (clock jump back, vins_core/stamp_jump.h): then the queued
// images of the old timeline go (that stream's, and the other's later than this one) and the new one is queued.
// A front image older than the other stream's front by more than the tolerance can never be paired: dropped as
// unpaired. A stream that stops must not grow the other one without bound: beyond max_queue images the oldest goes.
template <class T>
class StereoPairer {
 public:
  struct Pair {
    int64_t stamp_ns;  // the left stamp
    T left, right;
  };
  StereoPairer(int64_t tolerance_ns, size_t max_queue = 30) : tolerance_ns_(tolerance_ns), max_queue_(max_queue) {}

  // Queues one image; returns the pairs it completed, oldest first. Each dropped image adds one line to *notes
  // (stream names in the lines: names[0], names[1]).
  std::vector<Pair> push(int stream, int64_t stamp_ns, T item, const std::string names[2],
                         std::vector<std::string>* notes);

  int64_t unpaired() const { return unpaired_; }
  int64_t outOfOrder() const { return out_of_order_; }
  size_t queued(int stream) const { return queue_[stream].size(); }

 private:
  int64_t tolerance_ns_;
  size_t max_queue_;
  std::deque<std::pair<int64_t, T>> queue_[2];
  int64_t last_ns_[2] = {-1, -1};
  int64_t unpaired_ = 0, out_of_order_ = 0;
};

// Checks IMU samples before they reach the predictor: non-finite and out-of-order (or repeated) samples are skipped
// and counted; a hole longer than max_gap_ns before a sample is counted as a gap (the eq. 1-3 integration then
// refuses the frame intervals across it, and those frames are tracked without prediction).
class ImuGate {
 public:
  // kClockJumpBack: a sample more than kStampBackToleranceS before the last (vins_core/stamp_jump.h), accepted as
  // the start of a new timeline.
  enum class Verdict { kAccepted, kAcceptedAfterGap, kNonFinite, kOutOfOrder, kClockJumpBack };
  explicit ImuGate(int64_t max_gap_ns) : max_gap_ns_(max_gap_ns) {}
  Verdict check(int64_t t_ns, const Eigen::Vector3d& gyro);
  bool accepted(Verdict v) const { return v != Verdict::kNonFinite && v != Verdict::kOutOfOrder; }
  // One line for a skipped or gap sample, empty for a good one.
  std::string describe(Verdict v, const std::string& topic) const;

  int64_t nonFinite() const { return non_finite_; }
  int64_t outOfOrder() const { return out_of_order_; }
  int64_t gaps() const { return gaps_; }
  int64_t clockJumps() const { return clock_jumps_; }
  int64_t lastStampNs() const { return last_ns_; }
  int64_t lastGapNs() const { return last_gap_ns_; }

 private:
  int64_t max_gap_ns_;
  int64_t last_ns_ = -1, last_gap_ns_ = 0;
  int64_t non_finite_ = 0, out_of_order_ = 0, gaps_ = 0, clock_jumps_ = 0, jump_from_ns_ = 0;
};

// Decides when to warn that the IMU is missing: once, after `frames` consecutive stereo pairs tracked without the
// eq. 1-5 prediction while no IMU sample newer than `max_age_ns` before the pair exists (a late first IMU message at
// start-up is not reported). Frames tracked without prediction while prediction is on are counted either way.
class ImuWatch {
 public:
  explicit ImuWatch(int frames = 10, int64_t max_age_ns = 500'000'000) : frames_(frames), max_age_ns_(max_age_ns) {}
  // Call per tracked pair; returns the warning once, empty otherwise. last_imu_ns < 0: no sample ever.
  std::string onFrame(int64_t stamp_ns, bool prediction_used, int64_t last_imu_ns, const std::string& imu_topic);
  int64_t framesWithoutPrediction() const { return without_; }
  bool warned() const { return warned_; }

 private:
  int frames_;
  int64_t max_age_ns_;
  int run_ = 0;
  int64_t without_ = 0;
  bool warned_ = false;
};

// One log line per stream for a refused image (the first of each stream), then silence; every refusal is counted.
class RefusalLog {
 public:
  // Returns the line to log (empty when that stream already logged one).
  std::string refuse(const std::string& stream, const std::string& reason);
  int64_t count() const { return count_; }
  int64_t count(const std::string& stream) const {
    auto it = per_stream_.find(stream);
    return it == per_stream_.end() ? 0 : it->second;
  }

 private:
  std::map<std::string, int64_t> per_stream_;
  int64_t count_ = 0;
};

// ---- StereoPairer implementation ----
template <class T>
std::vector<typename StereoPairer<T>::Pair> StereoPairer<T>::push(int stream, int64_t stamp_ns, T item,
                                                                  const std::string names[2],
                                                                  std::vector<std::string>* notes) {
  std::vector<Pair> out;
  if (vins_core::classifyStampJump(last_ns_[stream], stamp_ns, 1e9) == vins_core::StampJump::kBack) {
    notes->push_back(names[stream] + ": " + vins_core::describeStampJump(last_ns_[stream], stamp_ns, 1e9) +
                     " of the image queues");
    queue_[stream].clear();
    auto& other = queue_[1 - stream];
    while (!other.empty() && other.back().first > stamp_ns + tolerance_ns_) other.pop_back();
    last_ns_[stream] = -1;
  }
  if (stamp_ns <= last_ns_[stream]) {
    ++out_of_order_;
    notes->push_back(names[stream] + ": image stamp " + std::to_string(stamp_ns) + " ns is not after the previous " +
                     std::to_string(last_ns_[stream]) + " ns; skipped (" + std::to_string(out_of_order_) +
                     " out of order so far)");
    return out;
  }
  last_ns_[stream] = stamp_ns;
  queue_[stream].emplace_back(stamp_ns, std::move(item));
  while (!queue_[0].empty() && !queue_[1].empty()) {
    const int64_t tl = queue_[0].front().first, tr = queue_[1].front().first;
    if (std::llabs(tl - tr) <= tolerance_ns_) {
      out.push_back(Pair{tl, std::move(queue_[0].front().second), std::move(queue_[1].front().second)});
      queue_[0].pop_front();
      queue_[1].pop_front();
      continue;
    }
    const int drop = tl < tr ? 0 : 1;
    ++unpaired_;
    notes->push_back(names[drop] + ": image at " + std::to_string(queue_[drop].front().first) +
                     " ns has no partner on " + names[1 - drop] + " within " + std::to_string(tolerance_ns_) +
                     " ns; skipped (" + std::to_string(unpaired_) + " unpaired so far)");
    queue_[drop].pop_front();
  }
  for (int s = 0; s < 2; ++s)
    while (queue_[s].size() > max_queue_) {
      ++unpaired_;
      notes->push_back(names[s] + ": no images on " + names[1 - s] + "; dropped the image at " +
                       std::to_string(queue_[s].front().first) + " ns (" + std::to_string(unpaired_) +
                       " unpaired so far)");
      queue_[s].pop_front();
    }
  return out;
}

}  // namespace feature_tracker
