// Refusals of the back end's configuration loader, each naming the key and the file.
#include <gtest/gtest.h>

#include <fstream>

#include "vins_core/testing/config_refusal.h"
#include "vins_estimator/estimator_config.h"
#include "vins_estimator/measurement_buffer.h"
#include "vins_estimator/solver_options.h"
#include "vins_estimator/window_solver.h"

using vins_core::ConfigError;
using vins_estimator::EstimatorConfig;

namespace {

const std::string kConfig = std::string(VINS_SOURCE_DIR) + "/config/euroc/euroc_stereo_imu.yaml";

std::string mutated(const std::string& pattern, const std::string& replacement) {
  return vins_core::testing::mutatedConfig(kConfig, pattern, replacement, "est_config_mutated.yaml");
}

void expectRefusal(const std::string& path, const std::string& key) {
  vins_core::testing::expectRefusal([&] { EstimatorConfig::load(path); }, path, key);
}

}  // namespace

TEST(EstimatorConfig, LoadsTheEurocConfig) {
  const EstimatorConfig c = EstimatorConfig::load(kConfig);
  EXPECT_EQ(c.window_size, 10);
  EXPECT_EQ(c.max_num_iterations, 5);
  EXPECT_EQ(c.trust_region, vins_estimator::TrustRegion::kDogleg);
  EXPECT_EQ(c.ba_solver, vins_estimator::BaSolver::kSchur);
  EXPECT_DOUBLE_EQ(c.imu.acc_w, 3.0e-3);
  EXPECT_FALSE(c.pose_covariance);
  EXPECT_NEAR(c.calib.cam1.T_b_c(1, 3), 0.0453689425024, 1e-12);
}

TEST(EstimatorConfig, RefusesMissingKey) { expectRefusal(mutated("  window_size: 10[^\n]*\n", ""), "estimator.window_size"); }

TEST(EstimatorConfig, RefusesWrongType) {
  expectRefusal(mutated("window_size: 10", "window_size: ten"), "estimator.window_size");
  expectRefusal(mutated("estimate_extrinsic: false", "estimate_extrinsic: maybe"), "estimator.estimate_extrinsic");
  expectRefusal(mutated("pose_covariance: false", "pose_covariance: 2"), "estimator.pose_covariance");
  expectRefusal(mutated("estimate_td: true", "estimate_td: maybe"), "estimator.estimate_td");
}

// td beyond the first-order shift's range (time_offset_factor.h), and a missing td.
TEST(EstimatorConfig, RefusesTimeOffsetOutOfRange) {
  expectRefusal(mutated("  td: 0.0 ", "  td: 0.15 "), "estimator.td");
  expectRefusal(mutated("  td: 0.0 ", "  td: -0.2 "), "estimator.td");
  expectRefusal(mutated("  td: 0.0 [^\n]*\n", ""), "estimator.td");
}

TEST(EstimatorConfig, RefusesNonOrthonormalRotation) {
  expectRefusal(mutated("0.0125552670891, -0.999755099723", "0.5125552670891, -0.999755099723"), "cam1.body_T_cam");
}

TEST(EstimatorConfig, RefusesNegativeNoise) { expectRefusal(mutated("gyr_n: 1.6968e-4", "gyr_n: -1.6968e-4"), "imu.gyr_n"); }

TEST(EstimatorConfig, RefusesZeroImageSize) { expectRefusal(mutated("image_height: 480", "image_height: 0"), "cam0.image_height"); }

TEST(EstimatorConfig, RefusesUnknownKeyAndStrategy) {
  expectRefusal(mutated("  window_size: 10", "  window_size: 10\n  windowsize: 11"), "estimator.windowsize");
  expectRefusal(mutated("trust_region: dogleg", "trust_region: newton"), "estimator.trust_region");
  expectRefusal(mutated("ba_solver: schur", "ba_solver: lapack"), "estimator.ba_solver");
  expectRefusal(mutated("  ba_solver: schur[^\n]*\n", ""), "estimator.ba_solver");
}

// Paper 3.1 solver settings as the local BA receives them: Dogleg, at most 5 iterations, the time cap, a Schur solver.
TEST(EstimatorConfig, LocalBaSolverOptionsFollowTheConfig) {
  EstimatorConfig c = EstimatorConfig::load(kConfig);
  vins_estimator::SmallGainStop stop(c.ba_small_gain);
  ceres::Solver::Options o = vins_estimator::localBaSolverOptions(c, &stop);
  EXPECT_EQ(o.trust_region_strategy_type, ceres::DOGLEG);
  EXPECT_EQ(o.linear_solver_type, ceres::DENSE_SCHUR);
  EXPECT_EQ(o.max_num_iterations, 5);
  EXPECT_DOUBLE_EQ(o.max_solver_time_in_seconds, c.max_solver_time);
  EXPECT_GT(c.max_solver_time, 0.0);
  EXPECT_EQ(o.num_threads, 1);
  EXPECT_DOUBLE_EQ(o.function_tolerance, 1e-4);  // early stop of the local BA (docs/benchmarks.md, "Back end")
  EXPECT_FALSE(o.jacobi_scaling);
  ASSERT_EQ(o.callbacks.size(), 1u);
  EXPECT_EQ(o.callbacks[0], &stop);
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  c.trust_region = vins_estimator::TrustRegion::kLevenbergMarquardt;
  c.max_num_iterations = 3;
  c.max_solver_time = 0.01;
  c.ba_small_gain = 0.0;  // off
  o = vins_estimator::localBaSolverOptions(c, &stop);
  EXPECT_TRUE(o.callbacks.empty());
  EXPECT_EQ(o.trust_region_strategy_type, ceres::LEVENBERG_MARQUARDT);
  EXPECT_EQ(o.max_num_iterations, 3);
  EXPECT_DOUBLE_EQ(o.max_solver_time_in_seconds, 0.01);
}

// ba_solver: schur gets the same settings (window_solver.h), and Ceres' defaults for the tolerances it leaves.
TEST(EstimatorConfig, WindowSolverOptionsEqualTheCeresOnes) {
  EstimatorConfig c = EstimatorConfig::load(kConfig);
  vins_estimator::SmallGainStop stop(c.ba_small_gain);
  const ceres::Solver::Options o = vins_estimator::localBaSolverOptions(c, &stop);
  vins_estimator::WindowSolverOptions w = vins_estimator::windowSolverOptions(c, &stop);
  EXPECT_EQ(w.strategy, vins_estimator::TrustRegion::kDogleg);
  EXPECT_EQ(w.max_num_iterations, o.max_num_iterations);
  EXPECT_DOUBLE_EQ(w.max_solver_time_s, o.max_solver_time_in_seconds);
  EXPECT_DOUBLE_EQ(w.function_tolerance, o.function_tolerance);
  EXPECT_DOUBLE_EQ(w.parameter_tolerance, o.parameter_tolerance);
  EXPECT_DOUBLE_EQ(w.gradient_tolerance, o.gradient_tolerance);
  EXPECT_DOUBLE_EQ(o.min_relative_decrease, 1e-3);  // window_solver.cpp's constants are these defaults
  EXPECT_DOUBLE_EQ(o.initial_trust_region_radius, 1e4);
  EXPECT_DOUBLE_EQ(o.max_trust_region_radius, 1e16);
  EXPECT_DOUBLE_EQ(o.min_lm_diagonal, 1e-6);
  EXPECT_DOUBLE_EQ(o.max_lm_diagonal, 1e32);
  EXPECT_EQ(o.max_num_consecutive_invalid_steps, 5);
  EXPECT_EQ(o.dogleg_type, ceres::TRADITIONAL_DOGLEG);
  EXPECT_EQ(w.callback, &stop);
  c.ba_small_gain = 0.0;
  c.trust_region = vins_estimator::TrustRegion::kLevenbergMarquardt;
  w = vins_estimator::windowSolverOptions(c, &stop);
  EXPECT_EQ(w.callback, nullptr);
  EXPECT_EQ(w.strategy, vins_estimator::TrustRegion::kLevenbergMarquardt);
}

// SmallGainStop ends the solve after an accepted step that gained less than its threshold of the cost before it,
// never at the start point or after a rejected step.
TEST(SmallGainStop, StopsOnlyAfterASuccessfulSmallStep) {
  vins_estimator::SmallGainStop stop(3e-3);
  ceres::IterationSummary s;
  s.iteration = 0;
  s.cost = 100.0;
  s.cost_change = 0.0;
  s.step_is_successful = false;
  EXPECT_EQ(stop(s), ceres::SOLVER_CONTINUE);
  s.iteration = 1;
  s.step_is_successful = true;
  s.cost_change = 1.0;  // 1.0 / 101 = 1 % gained
  EXPECT_EQ(stop(s), ceres::SOLVER_CONTINUE);
  s.cost_change = 0.2;  // 0.2 / 100.2 = 0.2 %
  EXPECT_EQ(stop(s), ceres::SOLVER_TERMINATE_SUCCESSFULLY);
  s.step_is_successful = false;  // a rejected step leaves the cost where it was: go on with a smaller region
  EXPECT_EQ(stop(s), ceres::SOLVER_CONTINUE);
}

// Issue 12: the hover and standstill keys are loaded and validated.
TEST(EstimatorConfig, HoverAndStandstillKeys) {
  const EstimatorConfig c = EstimatorConfig::load(kConfig);
  EXPECT_DOUBLE_EQ(c.keyframe_max_interval, 2.0);
  EXPECT_FALSE(c.try_zupt);
  EXPECT_DOUBLE_EQ(c.zupt_max_velocity, 0.1);
  EXPECT_DOUBLE_EQ(c.zupt_noise_multiplier, 3.0);
  EXPECT_DOUBLE_EQ(c.zupt_max_disparity, 0.5);
  EXPECT_FALSE(c.zupt_only_at_beginning);
  expectRefusal(mutated("keyframe_max_interval: 2.0", "keyframe_max_interval: 20.0"), "estimator.keyframe_max_interval");
  expectRefusal(mutated("zupt_max_disparity: 0.5", "zupt_max_disparity: -1"), "estimator.zupt_max_disparity");
  expectRefusal(mutated("try_zupt: false", "try_zupt: often"), "estimator.try_zupt");
  expectRefusal(mutated("  zupt_noise_multiplier: 3.0[^\n]*\n", ""), "estimator.zupt_noise_multiplier");
  EXPECT_DOUBLE_EQ(c.init_bias_acc_sigma, 0.1);
  EXPECT_DOUBLE_EQ(c.init_bias_gyr_sigma, 0.01);
  expectRefusal(mutated("init_bias_acc_sigma: 0.1", "init_bias_acc_sigma: 0"), "estimator.init_bias_acc_sigma");
  expectRefusal(mutated("  init_bias_gyr_sigma: 0.01[^\n]*\n", ""), "estimator.init_bias_gyr_sigma");
  EXPECT_DOUBLE_EQ(c.extrinsic_prior_trans_m, 0.02);
  EXPECT_DOUBLE_EQ(c.extrinsic_prior_rot_deg, 1.0);
  expectRefusal(mutated("extrinsic_prior_trans_m: 0.02", "extrinsic_prior_trans_m: 0"), "estimator.extrinsic_prior_trans_m");
  expectRefusal(mutated("extrinsic_prior_rot_deg: 1.0", "extrinsic_prior_rot_deg: 45"), "estimator.extrinsic_prior_rot_deg");
  expectRefusal(mutated("  extrinsic_prior_rot_deg: 1.0[^\n]*\n", ""), "estimator.extrinsic_prior_rot_deg");
}

// Top-level max_stamp_jump [s] (vins_core/stamp_jump.h): loaded, range-checked, and above max_feature_gap.
TEST(EstimatorConfig, MaxStampJumpKey) {
  const EstimatorConfig c = EstimatorConfig::load(kConfig);
  EXPECT_DOUBLE_EQ(c.max_stamp_jump, 5.0);
  expectRefusal(mutated("max_stamp_jump: 5.0", "max_stamp_jump: 0.5"), "max_stamp_jump");
  expectRefusal(mutated("max_stamp_jump: 5.0", "max_stamp_jump: fast"), "max_stamp_jump");
  expectRefusal(mutated("max_stamp_jump: 5.0[^\n]*\n[^\n]*\n", ""), "max_stamp_jump");
  // 2 s is not above max_feature_gap 2.0 s: a bridged camera outage would look like a clock jump.
  expectRefusal(mutated("max_stamp_jump: 5.0", "max_stamp_jump: 2.0"), "max_stamp_jump");
}

// Queue bounds and outage timeouts (issue 15, measurement_buffer.h): loaded with their units, range-checked.
TEST(EstimatorConfig, FaultKeys) {
  const EstimatorConfig c = EstimatorConfig::load(kConfig);
  EXPECT_EQ(c.max_queued_frames, 10);
  EXPECT_EQ(c.max_queued_imu, 4000);
  EXPECT_DOUBLE_EQ(c.imu_timeout, 0.2);
  EXPECT_DOUBLE_EQ(c.camera_timeout, 0.2);
  const vins_estimator::BufferLimits l = vins_estimator::bufferLimits(c);
  EXPECT_EQ(l.max_frames, 10u);
  EXPECT_EQ(l.imu_timeout_ns, 200000000);
  expectRefusal(mutated("max_queued_frames: 10", "max_queued_frames: 1"), "estimator.max_queued_frames");
  expectRefusal(mutated("  max_queued_frames: 10[^\n]*\n", ""), "estimator.max_queued_frames");
  // (max_feature_gap 2 s + 1 s) x 200 Hz = 600 samples at least: the IMU of a bridged outage is never dropped.
  expectRefusal(mutated("max_queued_imu: 4000", "max_queued_imu: 500"), "estimator.max_queued_imu");
  expectRefusal(mutated("imu_timeout: 0.2", "imu_timeout: 0.005"), "estimator.imu_timeout");  // < 2 IMU periods
  expectRefusal(mutated("imu_timeout: 0.2", "imu_timeout: -1"), "estimator.imu_timeout");
  expectRefusal(mutated("camera_timeout: 0.2", "camera_timeout: 0"), "estimator.camera_timeout");
  expectRefusal(mutated("camera_timeout: 0.2", "camera_timeout: 11"), "estimator.camera_timeout");
}
