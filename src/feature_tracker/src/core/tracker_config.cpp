#include "feature_tracker/tracker_config.h"

#include <algorithm>

namespace feature_tracker {

TrackerConfig TrackerConfig::load(const std::string& path) {
  const vins_core::YamlConfig cfg(path);
  cfg.rejectUnknownKeys("", vins_core::knownTopLevelKeys());
  cfg.rejectUnknownKeys("feature_tracker",
                        {"max_cnt", "min_dist", "detection_rate", "quality_level", "detection_level", "F_threshold",
                         "epipolar_max_px", "stereo_offset_gain", "use_imu_prediction", "flow_back", "stereo_flow_back",
                         "klt_window", "klt_pyramid_levels", "klt_pyramid_levels_predicted", "stereo_pyramid_levels",
                         "stereo_sync_tolerance_ms", "equalize", "stereo_gain_compensation",
                         "max_mono_frames", "stereo_aware_detection",
                         "publish_debug_image", "image_bit_depth", "max_queued_pairs", "opencv_threads"});
  TrackerConfig c;
  c.source_file = path;
  c.imu_topic = cfg.getString("imu_topic");
  c.image0_topic = cfg.getString("image0_topic");
  c.image1_topic = cfg.getString("image1_topic");
  c.calib = vins_core::loadStereoCalib(cfg);
  c.imu = vins_core::loadImuNoise(cfg);
  const std::string s = "feature_tracker.";
  c.max_cnt = cfg.getPositiveInt(s + "max_cnt");
  c.min_dist = cfg.getPositiveInt(s + "min_dist");
  c.detection_rate = cfg.getPositive(s + "detection_rate");
  c.quality_level = cfg.getPositive(s + "quality_level");
  if (c.quality_level >= 1.0) cfg.fail(s + "quality_level", "must be below 1");
  c.detection_level = cfg.getInt(s + "detection_level");
  c.F_threshold = cfg.getPositive(s + "F_threshold");
  c.epipolar_max_px = cfg.getPositive(s + "epipolar_max_px");
  c.stereo_offset_gain = cfg.getNonNegative(s + "stereo_offset_gain");
  c.use_imu_prediction = cfg.getBool(s + "use_imu_prediction");
  c.flow_back = cfg.getBool(s + "flow_back");
  c.stereo_flow_back = cfg.getBool(s + "stereo_flow_back");
  c.klt_window = cfg.getPositiveInt(s + "klt_window");
  if (c.klt_window < 5 || c.klt_window % 2 == 0) cfg.fail(s + "klt_window", "must be an odd number >= 5");
  c.klt_pyramid_levels = cfg.getInt(s + "klt_pyramid_levels");
  if (c.klt_pyramid_levels < 0 || c.klt_pyramid_levels > 6) cfg.fail(s + "klt_pyramid_levels", "must be 0..6");
  if (c.detection_level < 0 || c.detection_level > std::min(2, c.klt_pyramid_levels))
    cfg.fail(s + "detection_level", "must be 0..min(2, klt_pyramid_levels)");
  c.klt_pyramid_levels_predicted = cfg.getInt(s + "klt_pyramid_levels_predicted");
  if (c.klt_pyramid_levels_predicted < 0 || c.klt_pyramid_levels_predicted > c.klt_pyramid_levels)
    cfg.fail(s + "klt_pyramid_levels_predicted", "must be 0..klt_pyramid_levels");
  c.stereo_pyramid_levels = cfg.getInt(s + "stereo_pyramid_levels");
  if (c.stereo_pyramid_levels < 0 || c.stereo_pyramid_levels > c.klt_pyramid_levels)
    cfg.fail(s + "stereo_pyramid_levels", "must be 0..klt_pyramid_levels");
  c.stereo_sync_tolerance_ms = cfg.getPositive(s + "stereo_sync_tolerance_ms");
  c.equalize = cfg.getBool(s + "equalize");
  c.stereo_gain_compensation = cfg.getBool(s + "stereo_gain_compensation");
  c.max_mono_frames = cfg.getInt(s + "max_mono_frames");
  if (c.max_mono_frames < 0) cfg.fail(s + "max_mono_frames", "must be >= 0 (0 keeps tracks without a right match)");
  c.stereo_aware_detection = cfg.getBool(s + "stereo_aware_detection");
  c.publish_debug_image = cfg.getBool(s + "publish_debug_image");
  c.image_bit_depth = cfg.getInt(s + "image_bit_depth");
  if (c.image_bit_depth < 8 || c.image_bit_depth > 16)
    cfg.fail(s + "image_bit_depth", "must be 8..16 (significant bits of mono16 images, e.g. 12)");
  c.max_queued_pairs = cfg.getPositiveInt(s + "max_queued_pairs");
  if (c.max_queued_pairs < 2 || c.max_queued_pairs > 1000) cfg.fail(s + "max_queued_pairs", "must be 2..1000 pairs");
  c.opencv_threads = cfg.getPositiveInt(s + "opencv_threads");
  if (c.opencv_threads > 16) cfg.fail(s + "opencv_threads", "must be 1..16");
  c.max_stamp_jump = vins_core::loadMaxStampJump(cfg);
  return c;
}

}  // namespace feature_tracker
