// The back end's one configuration struct (paper 2.2, 2.3, 3.1), loaded from the shared YAML and validated.
#pragma once

#include <string>

#include "vins_core/calibration.h"

namespace vins_estimator {

enum class TrustRegion { kDogleg, kLevenbergMarquardt };
// Solver of the local BA: Ceres (DENSE_SCHUR) or the hand-written window solver (window_solver.h), same steps.
enum class BaSolver { kCeres, kSchur };

struct EstimatorConfig {
  std::string source_file;
  std::string imu_topic = "/imu0";
  std::string output_path;
  vins_core::StereoCalib calib;  // T_b_c of both cameras (initial guess when estimate_extrinsic)
  vins_core::ImuNoise imu;

  int window_size = 10;               // N of eq. 16: the window holds N + 1 frames
  bool estimate_extrinsic = false;
  // With estimate_extrinsic: standard deviations of the configured T_b_c, a prior entered into the first
  // marginalization prior (extrinsic_prior_factor.h) [m], [deg].
  double extrinsic_prior_trans_m = 0.02;
  double extrinsic_prior_rot_deg = 1.0;
  // Camera-IMU time offset td [s], camera stamp + td = IMU time (VINS-Fusion's keys): estimated online as a window
  // state (time_offset_factor.h) from the initial value td, or held at td (docs/benchmarks.md "Time offset").
  // The shipped config estimates it (true); false here so that the core gtests' windows ask for it explicitly.
  bool estimate_td = false;
  double td = 0.0;
  static constexpr double kMaxTimeOffset = 0.1;  // [s], |td| limit of the first-order shift
  double keyframe_parallax = 20.0;    // [px]
  int min_tracked_for_keyframe = 20;
  int max_num_iterations = 5;         // paper 3.1
  double max_solver_time = 0.04;      // [s]
  // SmallGainStop threshold of the local BA (solver_options.h), 0 = off. A solver constant, not a YAML key:
  // `vins_backend_bench --small-gain` varies it to weigh speed against accuracy (docs/benchmarks.md).
  double ba_small_gain = 3e-3;
  // ba_solver: schur: a keyframe's prior is marginalized from the local BA's own last linearization at its solution
  // (the same residual blocks, then moved with the gauge anchor) instead of linearizing them once more after the
  // solve. A solver constant, not a YAML key: `vins_backend_bench --relinearize-marginalization` turns it off
  // for comparison (docs/benchmarks.md).
  bool marginalize_from_solve = true;
  TrustRegion trust_region = TrustRegion::kDogleg;
  BaSolver ba_solver = BaSolver::kCeres;
  double cauchy_scale = 1.0;          // eq. 19
  double reprojection_sigma_px = 1.5;
  double min_depth = 0.1, max_depth = 40.0;  // [m]
  int init_min_features = 30;
  double init_max_gravity_error = 0.5;       // [m/s^2]
  double max_bias_acc = 2.0, max_bias_gyr = 0.5;
  double max_position_jump = 5.0;            // [m]
  double max_rotation_jump_deg = 50.0;
  int min_tracked_features = 10;
  // Longest stretch without enough features (or without frames) that IMU propagation bridges while tracking;
  // the window resumes when features return, a longer loss resets [s].
  double max_feature_gap = 2.0;
  // Fault handling of the runners (issue 15, measurement_buffer.h, propagator.h): frames waiting for the back end
  // beyond max_queued_frames drop the oldest; IMU samples are kept up to max_queued_imu (memory limit only); a frame
  // more than imu_timeout [s] past the last IMU sample is dropped (IMU outage; the estimator resets when the IMU is
  // back); no window update for camera_timeout [s] marks the IMU-rate output stale (its covariance grows).
  int max_queued_frames = 10;
  int max_queued_imu = 4000;
  double imu_timeout = 0.2;
  double camera_timeout = 0.2;
  double max_stamp_jump = 5.0;  // [s] top-level key: a frame this far after the previous one (or going back) resets
  // Gauge of the window after each solve: the position and yaw of the oldest frame are unobservable (4 DOF), so
  // the solved window is moved back rigidly onto the oldest frame's pose before the solve (VINS-Fusion does
  // this for yaw and position): kYawPosition, kFullPose (its attitude too), or kNone.
  enum class GaugeAnchor { kNone, kYawPosition, kFullPose };
  GaugeAnchor gauge_anchor = GaugeAnchor::kYawPosition;
  // Marginal covariance of the newest pose and velocity after each solve (pose_covariance.h), published with the
  // odometry and written to covariance.csv; off: zero covariance (ROS "unknown") and no per-update cost. Off by
  // default: it costs ~6 ms CPU per update (covariance_cpu of vins_backend_bench, docs/benchmarks.md).
  bool pose_covariance = false;
  // Standard deviations of the bias prior of an initialization (bias_prior_factor.h), OpenVINS' initial bias
  // covariance: without it a still start trades tilt for accelerometer bias [m/s^2], [rad/s].
  double init_bias_acc_sigma = 0.1;
  double init_bias_gyr_sigma = 0.01;
  // Hover: the longest frame interval that dropping the second newest frame may leave (keyframe_policy.h) [s].
  double keyframe_max_interval = 2.0;
  // Standstill detection and zero-velocity constraint (standstill.h), OpenVINS' key names.
  bool try_zupt = false;  // off by default: docs/benchmarks.md "Hover and standstill"
  double zupt_max_velocity = 0.1;       // [m/s] estimated speed above which no standstill is declared
  double zupt_noise_multiplier = 3.0;   // IMU noise sigma multiplier of the quiet test and the constraint weights
  double zupt_max_disparity = 0.5;      // [px] mean feature motion between consecutive frames
  bool zupt_only_at_beginning = false;  // only until the first motion after initialization

  // Focal length used to express the pixel sigma on the normalized plane.
  double focal() const { return calib.cam0.meanFocal(); }

  // Throws vins_core::ConfigError naming the file and key.
  static EstimatorConfig load(const std::string& yaml_path);
};

}  // namespace vins_estimator
