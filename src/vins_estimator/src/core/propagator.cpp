// IMU-rate forward propagation of the latest optimized state (paper 3.1), midpoint rule in the world frame.
#include "vins_estimator/propagator.h"

#include <cmath>
#include <sstream>

#include "vins_estimator/imu_covariance.h"
#include "vins_estimator/math_utils.h"

namespace vins_estimator {

ImuPropagator::ImuPropagator(const Eigen::Vector3d& g_w, double buffer_seconds)
    : g_w_(g_w), buffer_ns_(static_cast<int64_t>(buffer_seconds * 1e9)) {}

void ImuPropagator::setFaultLimits(double stale_after_s, double max_imu_gap_s) {
  stale_after_ns_ = static_cast<int64_t>(stale_after_s * 1e9);
  max_gap_ns_ = static_cast<int64_t>(max_imu_gap_s * 1e9);
}

void ImuPropagator::addImu(int64_t t_ns, const Eigen::Vector3d& acc, const Eigen::Vector3d& gyr) {
  if (!acc.allFinite() || !gyr.allFinite() || (!buffer_.empty() && t_ns <= buffer_.back().t_ns)) {
    ++rejected_;
    return;
  }
  const Sample s{t_ns, acc, gyr};
  if (initialized_ && !buffer_.empty() && t_ns - buffer_.back().t_ns > max_gap_ns_) {
    std::ostringstream r;
    r << "IMU hole of " << (t_ns - buffer_.back().t_ns) * 1e-9 << " s: imu_propagate stops until the next window "
      << "state";
    events_.add(t_ns, "propagation_stopped", r.str());
    clear();
  }
  buffer_.push_back(s);
  while (buffer_.size() > 2 && buffer_.front().t_ns < t_ns - buffer_ns_) buffer_.pop_front();
  if (!initialized_ || t_ns <= state_.t_ns) return;
  if (!has_last_) {  // no sample was known at the state's stamp: hold this one back to it
    last_ = Sample{state_.t_ns, acc, gyr};
    has_last_ = true;
  }
  step(last_, s);
  last_ = s;
  updateStale();
}

void ImuPropagator::updateStale() {
  const bool stale = initialized_ && state_.t_ns - updated_ns_ > stale_after_ns_;
  if (stale == stale_) return;
  std::ostringstream r;
  if (stale) {
    ++stale_episodes_;
    r << "no window update for " << (state_.t_ns - updated_ns_) * 1e-9 << " s (> camera_timeout "
      << stale_after_ns_ * 1e-9 << " s): imu_propagate dead-reckons from the state at " << updated_ns_
      << " ns, its covariance grows";
  } else {
    r << "window update at " << updated_ns_ << " ns, " << (updated_ns_ - stale_since_ns_) * 1e-9
      << " s after the stale one";
  }
  events_.add(state_.t_ns, stale ? "stale_output" : "stale_output_end", r.str());
  if (stale) stale_since_ns_ = updated_ns_;
  stale_ = stale;
}

void ImuPropagator::reset(const NavState& optimized, const StateCovariance& cov, bool window_update) {
  // Staleness is judged after the buffered samples are re-applied below: a window update still further behind the
  // IMU than camera_timeout (a back end far behind) continues the episode instead of ending and restarting it.
  if (!initialized_ || window_update) updated_ns_ = optimized.t_ns;
  const bool keep_growth = !window_update && !cov.valid && stale_;  // the outage's growth goes on
  state_ = optimized;
  cov_known_ = cov.valid;
  if (!keep_growth) cov_ = cov;
  if (!cov_known_ && !keep_growth) {  // dead-reckoning growth from the state (reported only while stale)
    cov_ = StateCovariance();
    cov_.valid = true;
  }
  state_.q.normalize();
  initialized_ = true;
  has_last_ = false;
  if (buffer_.empty()) return updateStale();
  // Raw sample at the state's stamp: linear interpolation between the bracketing samples.
  size_t k = 0;
  while (k < buffer_.size() && buffer_[k].t_ns <= state_.t_ns) ++k;
  if (k == 0) {
    last_ = Sample{state_.t_ns, buffer_.front().acc, buffer_.front().gyr};
  } else if (k == buffer_.size()) {
    last_ = Sample{state_.t_ns, buffer_.back().acc, buffer_.back().gyr};
  } else {
    const Sample& a = buffer_[k - 1];
    const Sample& b = buffer_[k];
    const double f = static_cast<double>(state_.t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
    last_ = Sample{state_.t_ns, (1.0 - f) * a.acc + f * b.acc, (1.0 - f) * a.gyr + f * b.gyr};
  }
  has_last_ = true;
  for (; k < buffer_.size(); ++k) {
    step(last_, buffer_[k]);
    last_ = buffer_[k];
  }
  updateStale();
}

void ImuPropagator::clear() {
  buffer_.clear();
  initialized_ = false;
  has_last_ = false;
  state_ = NavState();
  cov_ = StateCovariance();
  cov_known_ = stale_ = false;
}

void ImuPropagator::step(const Sample& from, const Sample& to) {
  const double dt = static_cast<double>(to.t_ns - from.t_ns) * 1e-9;
  if (dt <= 0.0) return;
  // World-frame kinematics with a_meas = R^T (a_w + g_w) (eq. 20 convention).
  const Eigen::Vector3d a0 = state_.q * (from.acc - state_.b_a) - g_w_;
  const Eigen::Vector3d w = 0.5 * (from.gyr + to.gyr) - state_.b_g;
  const Eigen::Matrix3d R0 = state_.q.toRotationMatrix();
  state_.q = (state_.q * deltaQ(w * dt)).normalized();
  const Eigen::Vector3d a1 = state_.q * (to.acc - state_.b_a) - g_w_;
  const Eigen::Vector3d a = 0.5 * (a0 + a1);
  state_.p += state_.v * dt + 0.5 * a * dt * dt;
  state_.v += a * dt;
  state_.t_ns = to.t_ns;
  if (cov_.valid)
    propagateImuCovariance(&cov_, R0, state_.q.toRotationMatrix(), from.acc - state_.b_a, to.acc - state_.b_a, dt,
                           noise_);
}

}  // namespace vins_estimator
