// Standstill (zero-velocity update) for the sliding window, after OpenVINS' UpdaterZeroVelocity and its options
// try_zupt, zupt_max_velocity, zupt_noise_multiplier, zupt_max_disparity, zupt_only_at_beginning.
// A frame interval is still when the IMU is quiet (gyro at its bias, accelerometer constant, within
// zupt_noise_multiplier times the noise densities), the features do not move (mean disparity to the previous
// frame below zupt_max_disparity px over >= 20 common tracks) and the estimated speed is below zupt_max_velocity,
// for 3 intervals in a row (a hovering body passes through single quiet intervals at the turning points of its
// wobble; a rest lasts).
// Each still frame then gets a zero-velocity factor, and a zero-motion factor to the frame before it, weighted by
// the IMU noise over its interval: the IMU factor (eq. 20) alone leaves the speed to drift with the bias while
// the parallax is too small to hold it.
#pragma once

#include <memory>
#include <unordered_map>
#include <vector>

#include <ceres/problem.h>

#include "vins_core/calibration.h"
#include "vins_core/feature_frame.h"
#include "vins_core/imu_types.h"
#include "vins_estimator/ba_problem.h"
#include "vins_estimator/estimator_config.h"
#include "vins_estimator/marginalization.h"
#include "vins_estimator/nav_state.h"
#include "vins_estimator/sliding_window.h"

namespace vins_estimator {

struct StandstillOptions {
  bool enabled = true;
  double max_velocity = 0.1;     // [m/s]
  double noise_multiplier = 3.0;
  double max_disparity_px = 0.5;
  bool only_at_beginning = false;
  double focal = 460.0;          // [px], disparity on the normalized plane -> pixels
  vins_core::ImuNoise imu;       // densities and rate
};
StandstillOptions standstillOptions(const EstimatorConfig& c);

// The per-interval test. Sees every frame (it keeps the previous frame's feature positions).
class StandstillDetector {
 public:
  explicit StandstillDetector(const StandstillOptions& o) : o_(o) {}
  void clear();  // after a reset: no previous frame, the only_at_beginning latch re-armed
  // Whether (previous frame, frame] was still; `prev` is the estimate at the previous frame (biases, speed),
  // `tracking` false only records the frame.
  bool update(const vins_core::FeatureFrame& frame, const std::vector<vins_core::ImuSample>& imu,
              const NavState& prev, bool tracking);
  // Quiet-IMU statistic of the samples: chi^2 per degree of freedom in units of the (multiplied) noise, <= 1 quiet.
  double imuStatistic(const std::vector<vins_core::ImuSample>& imu, const Eigen::Vector3d& b_g) const;
  double lastDisparityPx() const { return disparity_px_; }
  bool active() const { return quiet_run_ >= kMinQuietIntervals; }  // the last update's answer

  static constexpr int kMinQuietIntervals = 3;

 private:
  StandstillOptions o_;
  std::unordered_map<int, Eigen::Vector2d> prev_xy_;  // normalized left points of the previous frame by track id
  double disparity_px_ = -1.0;
  int quiet_run_ = 0;  // consecutive quiet intervals up to the last frame
  bool moved_ = false;
};

// Still flags of the window's frames (moved along with the window) and the constraints they add.
class StandstillWindow {
 public:
  StandstillWindow(int frames, const StandstillOptions& o);
  void clear();
  void set(int k, bool still, double interval_s);  // frame k's interval (k - 1, k] of interval_s seconds
  bool still(int k) const { return still_[k]; }
  void dropOldest(int n);        // n = frames before the drop
  // The merged interval is still only if both were; its zero-motion variances are the sum of the two (the two
  // factors in series), its zero velocity the newest frame's.
  void dropSecondNewest(int n);
  // Local BA: zero velocity on still frames 0..idx, zero motion (k - 1, k) for still k >= 1.
  void addResiduals(BaProblem* problem, SlidingWindow& w, int idx,
                    std::vector<std::unique_ptr<ceres::CostFunction>>* owned) const;
  // Marginalization of frame 0: its zero velocity and the zero motion 0 -> 1 go into the prior.
  void addToMarginalization(MarginalizationInfo* info, SlidingWindow& w) const;

 private:
  StandstillOptions o_;
  std::vector<char> still_;
  std::vector<double> sigma_v_, var_p_, var_th_;  // per frame: speed sigma, zero-motion variances to frame k - 1
};

}  // namespace vins_estimator
