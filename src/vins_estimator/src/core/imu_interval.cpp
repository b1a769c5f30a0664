#include "vins_estimator/imu_interval.h"

#include <algorithm>
#include <sstream>

namespace vins_estimator {

namespace {
using vins_core::ImuSample;

bool finiteSample(const ImuSample& s) { return s.acc.allFinite() && s.gyr.allFinite(); }

bool anyNonFinite(const std::vector<ImuSample>& imu) {
  for (const auto& s : imu)
    if (!finiteSample(s)) return true;
  return false;
}

// The sample at the stamp t1: interpolated between the finite samples around it, or the nearest finite one.
bool sampleAtStamp(const std::vector<ImuSample>& imu, int64_t t1, ImuSample* out) {
  const ImuSample* before = nullptr;
  const ImuSample* after = nullptr;
  for (const auto& s : imu) {
    if (!finiteSample(s)) continue;
    if (s.t_ns <= t1) before = &s;
    if (s.t_ns >= t1 && !after) after = &s;
  }
  if (!before && !after) return false;
  if (before && after && after->t_ns > before->t_ns) {
    const double w = double(t1 - before->t_ns) / double(after->t_ns - before->t_ns);
    out->acc = (1 - w) * before->acc + w * after->acc;
    out->gyr = (1 - w) * before->gyr + w * after->gyr;
  } else {
    const ImuSample* s = before ? before : after;
    out->acc = s->acc;
    out->gyr = s->gyr;
  }
  out->t_ns = t1;
  return true;
}
}  // namespace

bool ImuIntervalBuffer::open(int64_t stamp_ns, const std::vector<ImuSample>& imu, std::string* invalid_reason) {
  ImuSample s;
  if (sampleAtStamp(imu, stamp_ns, &s)) {
    start_ = s;
    have_start_ = true;
  }
  if (anyNonFinite(imu)) {
    *invalid_reason = "non-finite IMU sample";
    return false;
  }
  if (!have_start_) {
    *invalid_reason = "no IMU sample for the first frame";
    return false;
  }
  return true;
}

std::unique_ptr<ImuPreintegration> ImuIntervalBuffer::integrate(int64_t t1, const std::vector<ImuSample>& imu,
                                                                const Eigen::Vector3d& b_a,
                                                                const Eigen::Vector3d& b_g, EventLog* events,
                                                                std::string* invalid_reason, double max_interval_s) {
  const double interval = (t1 - start_.t_ns) * 1e-9;
  const bool non_finite = anyNonFinite(imu);
  if (non_finite || interval > max_interval_s) {
    ImuSample s;
    if (sampleAtStamp(imu, t1, &s)) start_ = s;
    if (non_finite) {
      *invalid_reason = "non-finite IMU sample";
    } else {
      std::ostringstream os;
      os << "IMU interval of " << interval << " s between frames";
      *invalid_reason = os.str();
    }
    return nullptr;
  }
  auto pre = std::make_unique<ImuPreintegration>(start_.acc, start_.gyr, b_a, b_g, noise_);
  ImuSample prev = start_;
  double max_dt = 0.0;
  for (const auto& s : imu) {
    if (s.t_ns <= prev.t_ns) continue;
    if (s.t_ns <= t1) {
      const double dt = (s.t_ns - prev.t_ns) * 1e-9;
      max_dt = std::max(max_dt, dt);
      pre->push(dt, s.acc, s.gyr);
      prev = s;
    } else {
      // First sample past the stamp: interpolate to the stamp, integrate up to it only.
      const double w = double(t1 - prev.t_ns) / double(s.t_ns - prev.t_ns);
      ImuSample m;
      m.t_ns = t1;
      m.acc = (1 - w) * prev.acc + w * s.acc;
      m.gyr = (1 - w) * prev.gyr + w * s.gyr;
      if (t1 > prev.t_ns) {
        max_dt = std::max(max_dt, (t1 - prev.t_ns) * 1e-9);
        pre->push((t1 - prev.t_ns) * 1e-9, m.acc, m.gyr);
      }
      prev = m;
      break;
    }
  }
  if (prev.t_ns < t1) {
    // IMU stream behind the frame: hold the last sample to the stamp and say so.
    max_dt = std::max(max_dt, (t1 - prev.t_ns) * 1e-9);
    pre->push((t1 - prev.t_ns) * 1e-9, prev.acc, prev.gyr);
    events->add(t1, "imu_short", "IMU samples end before the frame stamp; last sample held");
    prev.t_ns = t1;
  }
  if (pre->has_gap || max_dt > ImuPreintegration::kMaxGapSeconds) {
    ++gaps_;
    std::ostringstream os;
    os << "IMU gap of " << max_dt * 1e3 << " ms (> 50 ms) integrated";
    events->add(t1, "imu_gap", os.str());
  }
  start_ = prev;
  return pre;
}

}  // namespace vins_estimator
