#include "feature_tracker/input_guard.h"

#include "vins_core/stamp_jump.h"

#include <cmath>
#include <sstream>

#include <opencv2/imgproc.hpp>

namespace feature_tracker {

ImuGate::Verdict ImuGate::check(int64_t t_ns, const Eigen::Vector3d& gyro) {
  if (!gyro.allFinite()) {
    ++non_finite_;
    return Verdict::kNonFinite;
  }
  if (vins_core::classifyStampJump(last_ns_, t_ns, 1e9) == vins_core::StampJump::kBack) {
    ++clock_jumps_;  // a restarted bag: the new timeline starts here
    jump_from_ns_ = last_ns_;
    last_ns_ = t_ns;
    return Verdict::kClockJumpBack;
  }
  if (last_ns_ >= 0 && t_ns <= last_ns_) {
    ++out_of_order_;
    return Verdict::kOutOfOrder;
  }
  const bool gap = last_ns_ >= 0 && t_ns - last_ns_ > max_gap_ns_;
  if (gap) {
    ++gaps_;
    last_gap_ns_ = t_ns - last_ns_;
  }
  last_ns_ = t_ns;
  return gap ? Verdict::kAcceptedAfterGap : Verdict::kAccepted;
}

std::string ImuGate::describe(Verdict v, const std::string& topic) const {
  std::ostringstream os;
  switch (v) {
    case Verdict::kAccepted:
      return "";
    case Verdict::kNonFinite:
      os << topic << ": non-finite angular velocity; sample skipped (" << non_finite_ << " so far)";
      break;
    case Verdict::kClockJumpBack:
      os << topic << ": IMU " << vins_core::describeStampJump(jump_from_ns_, last_ns_, 1e9) << " (" << clock_jumps_
         << " so far)";
      break;
    case Verdict::kOutOfOrder:
      os << topic << ": sample not after the previous one (" << last_ns_ << " ns); skipped (" << out_of_order_
         << " so far)";
      break;
    case Verdict::kAcceptedAfterGap:
      os << topic << ": gap of " << 1e-6 * static_cast<double>(last_gap_ns_) << " ms before the sample at " << last_ns_
         << " ns (limit " << 1e-6 * static_cast<double>(max_gap_ns_)
         << " ms); frames across it are tracked without prediction (" << gaps_ << " gaps so far)";
      break;
  }
  return os.str();
}

std::string ImuWatch::onFrame(int64_t stamp_ns, bool prediction_used, int64_t last_imu_ns,
                              const std::string& imu_topic) {
  if (prediction_used) {
    run_ = 0;
    return "";
  }
  ++without_;
  const bool imu_missing = last_imu_ns < 0 || stamp_ns - last_imu_ns > max_age_ns_;
  run_ = imu_missing ? run_ + 1 : 0;
  if (warned_ || run_ < frames_) return "";
  warned_ = true;
  std::ostringstream os;
  os << imu_topic << ": "
     << (last_imu_ns < 0 ? std::string("no IMU sample received")
                         : "no IMU sample for " + std::to_string((stamp_ns - last_imu_ns) / 1'000'000) + " ms")
     << " after " << frames_ << " stereo pairs; tracking without the eq. 1-5 prediction (warned once)";
  return os.str();
}

std::string RefusalLog::refuse(const std::string& stream, const std::string& reason) {
  ++count_;
  if (per_stream_[stream]++ > 0) return "";
  // Reasons from StereoTracker::checkImage already start with the stream name.
  const std::string prefix = stream + ": ";
  const std::string why = reason.compare(0, prefix.size(), prefix) == 0 ? reason.substr(prefix.size()) : reason;
  return prefix + "frame skipped: " + why + " (logged once for this stream; all such frames are counted)";
}

}  // namespace feature_tracker
