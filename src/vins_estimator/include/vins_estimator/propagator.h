// IMU-rate state output (paper 3.1): the latest optimized state propagated forward with every new IMU sample
// (midpoint rule). reset() to a new optimized state re-applies the buffered samples after it. Given the state's
// covariance (pose_covariance.h) and the noise densities, it carries that too (imu_covariance.h).
//
// Faults (issue 15): with no window update for stale_after (a camera outage, or a back end far behind) the output
// goes on from the last state and is marked stale: event "stale_output", and covariance() becomes valid even
// when the window gave none (pose_covariance off): the dead-reckoning covariance since the last window state,
// started at zero and grown with the IMU noise, so a reader of nav_msgs/Odometry sees the uncertainty grow with
// the outage (OpenVINS users read it there). A window update that brings the output within stale_after of the
// newest IMU sample ends it ("stale_output_end"); one still further behind continues the episode. An IMU hole longer
// than max_imu_gap stops the output (nothing to propagate across) until the next reset().
#pragma once

#include <cstdint>
#include <deque>

#include <Eigen/Core>

#include <string>
#include <vector>

#include "vins_core/imu_types.h"
#include "vins_estimator/estimator_events.h"
#include "vins_estimator/nav_state.h"
#include "vins_estimator/pose_covariance.h"

namespace vins_estimator {

class ImuPropagator {
 public:
  // g_w = W g = [0 0 g]^T (eq. 20 convention: the accelerometer measures R_w_b^T (a_w + g_w)).
  // buffer_seconds: how much IMU history is kept for re-application after reset().
  explicit ImuPropagator(const Eigen::Vector3d& g_w, double buffer_seconds = 2.0);

  // Buffer one raw sample and, once a state is set, propagate it to t_ns. Non-finite samples or stamps
  // not after the previous one are ignored and counted (rejectedSamples()).
  void addImu(int64_t t_ns, const Eigen::Vector3d& acc, const Eigen::Vector3d& gyr);

  // Restart from an optimized state: propagate it through the buffered samples later than state.t_ns.
  // cov: the state's covariance (none: invalid, then covariance() stays invalid until the next reset).
  // window_update false: a state the estimator dead-reckoned itself (a bridged feature gap, feature_gap.h), which
  // neither ends nor delays staleness.
  void reset(const NavState& optimized, const StateCovariance& cov = StateCovariance(), bool window_update = true);
  // Noise densities of the covariance propagation (zero until set: the covariance then only moves with F).
  void setNoise(const vins_core::ImuNoise& noise) { noise_ = noise; }
  // [s] config estimator.camera_timeout and estimator.imu_timeout (unset: never stale, any hole propagated).
  void setFaultLimits(double stale_after_s, double max_imu_gap_s);

  // Forget the state and the buffer (estimator reset).
  void clear();

  bool initialized() const { return initialized_; }
  const NavState& state() const { return state_; }
  // The window's covariance carried forward; while stale without one, the dead-reckoning growth (header).
  StateCovariance covariance() const { return cov_known_ || stale_ ? cov_ : StateCovariance(); }
  bool stale() const { return stale_; }
  int staleEpisodes() const { return stale_episodes_; }
  std::vector<EstimatorEvent> takeEvents() { return events_.take(); }
  int rejectedSamples() const { return rejected_; }
  size_t bufferedSamples() const { return buffer_.size(); }

 private:
  struct Sample {
    int64_t t_ns;
    Eigen::Vector3d acc, gyr;
  };
  void step(const Sample& from, const Sample& to);  // midpoint from state_.t_ns == from.t_ns to to.t_ns
  void updateStale();  // stale_ from the age of the last window state, with the transition's event

  Eigen::Vector3d g_w_;
  int64_t buffer_ns_;
  std::deque<Sample> buffer_;
  NavState state_;
  StateCovariance cov_;
  vins_core::ImuNoise noise_;
  Sample last_;  // raw sample at state_.t_ns (interpolated after reset)
  bool initialized_ = false;
  bool has_last_ = false;  // last_ is valid (false after reset() with an empty buffer)
  int rejected_ = 0;
  bool cov_known_ = false;  // reset() was given a valid covariance
  bool stale_ = false;
  int stale_episodes_ = 0;
  int64_t updated_ns_ = 0;  // stamp of the last window state (reset())
  int64_t stale_since_ns_ = 0;  // updated_ns_ when the current stale episode began
  int64_t stale_after_ns_ = INT64_MAX, max_gap_ns_ = INT64_MAX;
  EventLog events_;
};

}  // namespace vins_estimator
