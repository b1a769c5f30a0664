#include "vins_estimator/estimator_config.h"

#include <cmath>
#include <initializer_list>
#include <string>
#include <utility>

namespace vins_estimator {

using vins_core::YamlConfig;

namespace {
// One of a fixed set of names; anything else is refused naming the key and the accepted names.
template <class E>
E choice(const YamlConfig& cfg, const std::string& key, std::initializer_list<std::pair<const char*, E>> options) {
  const std::string value = cfg.getString(key);
  std::string names;
  for (const auto& [name, e] : options) {
    if (value == name) return e;
    names += (names.empty() ? "" : " | ") + std::string(name);
  }
  cfg.fail(key, "unknown value '" + value + "' (" + names + ")");
}

// Keyframe bound and zero-velocity update (issue 12, hover and standstill).
void loadStandstillKeys(const YamlConfig& cfg, EstimatorConfig* c) {
  const std::string s = "estimator.";
  c->keyframe_max_interval = cfg.getPositive(s + "keyframe_max_interval");
  if (c->keyframe_max_interval > 10.0) cfg.fail(s + "keyframe_max_interval", "must be at most 10 s");
  c->try_zupt = cfg.getBool(s + "try_zupt");
  c->zupt_max_velocity = cfg.getPositive(s + "zupt_max_velocity");
  c->zupt_noise_multiplier = cfg.getPositive(s + "zupt_noise_multiplier");
  c->zupt_max_disparity = cfg.getPositive(s + "zupt_max_disparity");
  c->zupt_only_at_beginning = cfg.getBool(s + "zupt_only_at_beginning");
  c->init_bias_acc_sigma = cfg.getPositive(s + "init_bias_acc_sigma");
  c->init_bias_gyr_sigma = cfg.getPositive(s + "init_bias_gyr_sigma");
}
// Queue bounds and outage timeouts (issue 15, measurement_buffer.h).
void loadFaultKeys(const YamlConfig& cfg, EstimatorConfig* c) {
  const std::string s = "estimator.";
  c->max_queued_frames = cfg.getPositiveInt(s + "max_queued_frames");
  if (c->max_queued_frames < 2 || c->max_queued_frames > 1000)
    cfg.fail(s + "max_queued_frames", "must be 2..1000 frames");
  c->max_queued_imu = cfg.getPositiveInt(s + "max_queued_imu");
  // A memory limit only: it must hold the IMU of the longest bridged camera outage with a second to spare.
  const double need = (c->max_feature_gap + 1.0) * c->imu.rate_hz;
  if (c->max_queued_imu < need)
    cfg.fail(s + "max_queued_imu", "must hold (estimator.max_feature_gap + 1 s) x imu.rate_hz = " +
                                       std::to_string(static_cast<int>(std::ceil(need))) + " samples at least");
  c->imu_timeout = cfg.getPositive(s + "imu_timeout");
  if (c->imu_timeout < 2.0 / c->imu.rate_hz || c->imu_timeout > 5.0)
    cfg.fail(s + "imu_timeout", "must be between two IMU periods (2 / imu.rate_hz) and 5 s");
  c->camera_timeout = cfg.getPositive(s + "camera_timeout");
  if (c->camera_timeout > 10.0) cfg.fail(s + "camera_timeout", "must be at most 10 s");
}
}  // namespace

EstimatorConfig EstimatorConfig::load(const std::string& path) {
  const vins_core::YamlConfig cfg(path);
  cfg.rejectUnknownKeys("", vins_core::knownTopLevelKeys());
  cfg.rejectUnknownKeys("estimator",
                        {"window_size", "estimate_extrinsic", "extrinsic_prior_trans_m", "extrinsic_prior_rot_deg", "estimate_td", "td", "keyframe_parallax",
                         "min_tracked_for_keyframe",
                         "max_num_iterations", "max_solver_time", "trust_region", "ba_solver", "cauchy_scale",
                         "reprojection_sigma_px", "min_depth", "max_depth", "init_min_features",
                         "init_max_gravity_error", "max_bias_acc", "max_bias_gyr", "max_position_jump",
                         "max_rotation_jump_deg", "min_tracked_features", "max_feature_gap", "gauge_anchor",
                         "keyframe_max_interval", "try_zupt", "zupt_max_velocity", "zupt_noise_multiplier",
                         "zupt_max_disparity", "zupt_only_at_beginning", "pose_covariance",
                         "init_bias_acc_sigma", "init_bias_gyr_sigma", "max_queued_frames", "max_queued_imu",
                         "imu_timeout", "camera_timeout"});
  EstimatorConfig c;
  c.source_file = path;
  c.imu_topic = cfg.getString("imu_topic");
  c.output_path = cfg.getString("output_path");
  c.calib = vins_core::loadStereoCalib(cfg);
  c.imu = vins_core::loadImuNoise(cfg);
  const std::string s = "estimator.";
  c.window_size = cfg.getPositiveInt(s + "window_size");
  if (c.window_size < 2 || c.window_size > 30) cfg.fail(s + "window_size", "must be between 2 and 30");
  c.estimate_extrinsic = cfg.getBool(s + "estimate_extrinsic");
  c.extrinsic_prior_trans_m = cfg.getPositive(s + "extrinsic_prior_trans_m");
  c.extrinsic_prior_rot_deg = cfg.getPositive(s + "extrinsic_prior_rot_deg");
  if (c.extrinsic_prior_rot_deg > 30.0)
    cfg.fail(s + "extrinsic_prior_rot_deg", "must be at most 30 deg (a guess further off does not converge)");
  c.estimate_td = cfg.getBool(s + "estimate_td");
  c.td = cfg.getDouble(s + "td");
  // The observations are shifted along their velocities (first order): an offset this large belongs in the stamps.
  if (!(std::abs(c.td) <= kMaxTimeOffset))
    cfg.fail(s + "td", "must be within +-0.1 s (larger offsets belong in the stamps)");
  c.keyframe_parallax = cfg.getPositive(s + "keyframe_parallax");
  c.min_tracked_for_keyframe = cfg.getPositiveInt(s + "min_tracked_for_keyframe");
  c.max_num_iterations = cfg.getPositiveInt(s + "max_num_iterations");
  c.max_solver_time = cfg.getPositive(s + "max_solver_time");
  c.trust_region = choice<TrustRegion>(
      cfg, s + "trust_region",
      {{"dogleg", TrustRegion::kDogleg}, {"levenberg_marquardt", TrustRegion::kLevenbergMarquardt}});
  c.ba_solver = choice<BaSolver>(cfg, s + "ba_solver", {{"schur", BaSolver::kSchur}, {"ceres", BaSolver::kCeres}});
  c.cauchy_scale = cfg.getPositive(s + "cauchy_scale");
  c.reprojection_sigma_px = cfg.getPositive(s + "reprojection_sigma_px");
  c.min_depth = cfg.getPositive(s + "min_depth");
  c.max_depth = cfg.getPositive(s + "max_depth");
  if (c.max_depth <= c.min_depth) cfg.fail(s + "max_depth", "must be greater than estimator.min_depth");
  c.init_min_features = cfg.getPositiveInt(s + "init_min_features");
  c.init_max_gravity_error = cfg.getPositive(s + "init_max_gravity_error");
  c.max_bias_acc = cfg.getPositive(s + "max_bias_acc");
  c.max_bias_gyr = cfg.getPositive(s + "max_bias_gyr");
  c.max_position_jump = cfg.getPositive(s + "max_position_jump");
  c.max_rotation_jump_deg = cfg.getPositive(s + "max_rotation_jump_deg");
  c.min_tracked_features = cfg.getPositiveInt(s + "min_tracked_features");
  c.max_feature_gap = cfg.getNonNegative(s + "max_feature_gap");
  if (c.max_feature_gap > 10.0) cfg.fail(s + "max_feature_gap", "must be at most 10 s (IMU-only drift)");
  c.max_stamp_jump = vins_core::loadMaxStampJump(cfg);
  if (c.max_stamp_jump <= c.max_feature_gap)
    cfg.fail("max_stamp_jump", "must exceed estimator.max_feature_gap (a bridged camera outage is not a clock jump)");
  using GaugeAnchor = EstimatorConfig::GaugeAnchor;
  c.gauge_anchor = choice<GaugeAnchor>(cfg, s + "gauge_anchor",
                                       {{"full_pose", GaugeAnchor::kFullPose},
                                        {"yaw_position", GaugeAnchor::kYawPosition},
                                        {"none", GaugeAnchor::kNone}});
  c.pose_covariance = cfg.getBool(s + "pose_covariance");
  loadStandstillKeys(cfg, &c);
  loadFaultKeys(cfg, &c);
  return c;
}

}  // namespace vins_estimator
