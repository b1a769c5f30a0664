// Every refusal of the front end's configuration loader, each naming the key and the file.
#include <gtest/gtest.h>

#include <fstream>

#include "feature_tracker/tracker_config.h"
#include "vins_core/testing/config_refusal.h"

using vins_core::ConfigError;
using feature_tracker::TrackerConfig;

namespace {

const std::string kConfig = std::string(VINS_SOURCE_DIR) + "/config/euroc/euroc_stereo_imu.yaml";

std::string mutated(const std::string& pattern, const std::string& replacement) {
  return vins_core::testing::mutatedConfig(kConfig, pattern, replacement, "ft_config_mutated.yaml");
}

void expectRefusal(const std::string& path, const std::string& key) {
  vins_core::testing::expectRefusal([&] { TrackerConfig::load(path); }, path, key);
}

}  // namespace

TEST(TrackerConfig, LoadsTheEurocConfig) {
  const TrackerConfig c = TrackerConfig::load(kConfig);
  EXPECT_EQ(c.max_cnt, 200);
  EXPECT_DOUBLE_EQ(c.detection_rate, 10.0);
  EXPECT_EQ(c.calib.cam0.width, 752);
  EXPECT_EQ(c.calib.cam1.height, 480);
  EXPECT_DOUBLE_EQ(c.calib.cam0.fx, 458.654);
  EXPECT_DOUBLE_EQ(c.calib.cam1.dist[0], -0.28368365);
  EXPECT_NEAR(c.calib.cam0.T_b_c(1, 3), -0.064676986768, 1e-12);
  // EuRoC stereo baseline is about 11 cm.
  const double baseline = c.calib.T_c1_c0().topRightCorner<3, 1>().norm();
  EXPECT_NEAR(baseline, 0.110, 0.002);
  EXPECT_DOUBLE_EQ(c.imu.gyr_n, 1.6968e-4);
}

TEST(TrackerConfig, RefusesMissingFile) { expectRefusal("/nonexistent/config.yaml", "cannot open"); }

TEST(TrackerConfig, RefusesMissingKey) {
  expectRefusal(mutated("  max_cnt: 200[^\n]*\n", ""), "feature_tracker.max_cnt");
}

TEST(TrackerConfig, RefusesWrongType) {
  expectRefusal(mutated("max_cnt: 200", "max_cnt: many"), "feature_tracker.max_cnt");
  expectRefusal(mutated("use_imu_prediction: true", "use_imu_prediction: 3.5"), "use_imu_prediction");
  expectRefusal(mutated("intrinsics: \\[458.654, 457.296, 367.215, 248.375\\]", "intrinsics: [458.654, 457.296]"),
                "cam0.intrinsics");
}

// One substitution each: the loader refuses the value naming its key.
struct BadValue {
  const char* pattern;
  const char* replacement;
  const char* key;
};
const BadValue kBadValues[] = {
    {"0.0148655429818, -0.999880929698", "0.3148655429818, -0.999880929698", "cam0.body_T_cam"},  // not orthonormal
    {"acc_n: 2.0e-3", "acc_n: -2.0e-3", "imu.acc_n"},                                            // negative noise
    {"gyr_w: 1.9393e-5", "gyr_w: -1.0", "imu.gyr_w"},
    {"image_width: 752", "image_width: 0", "cam0.image_width"},                                  // zero image size
    {"image_height: 480\n  intrinsics: \\[457", "image_height: 0\n  intrinsics: [457", "cam1.image_height"},
    {"  max_cnt: 200", "  max_cnt: 200\n  max_cnt_typo: 3", "feature_tracker.max_cnt_typo"},      // unknown key
    {"imu_topic:", "imu_topics: x\nimu_topic:", "imu_topics"},
    {"model: pinhole_radtan", "model: kannala", "cam0.model"},                                   // unknown model
    {"klt_window: 11", "klt_window: 10", "feature_tracker.klt_window"},                          // bad ranges
    {"epipolar_max_px: 1.5", "epipolar_max_px: 0", "feature_tracker.epipolar_max_px"},
    {"image_bit_depth: 16", "image_bit_depth: 7", "feature_tracker.image_bit_depth"},  // 8..16 bits
    {"image_bit_depth: 16", "image_bit_depth: 17", "feature_tracker.image_bit_depth"},
    {"  image_bit_depth: 16[^\n]*\n", "", "feature_tracker.image_bit_depth"},          // missing
    {"max_stamp_jump: 5.0", "max_stamp_jump: 4000", "max_stamp_jump"},                  // 1..3600 s
    {"max_queued_pairs: 10", "max_queued_pairs: 1", "feature_tracker.max_queued_pairs"},  // 2..1000 pairs
    {"max_queued_pairs: 10", "max_queued_pairs: 2.5", "feature_tracker.max_queued_pairs"},
    {"  max_queued_pairs: 10[^\n]*\n", "", "feature_tracker.max_queued_pairs"},
    {"opencv_threads: 1 ", "opencv_threads: 0 ", "feature_tracker.opencv_threads"},   // 1..16
    {"opencv_threads: 1 ", "opencv_threads: 17 ", "feature_tracker.opencv_threads"},
    {"  opencv_threads: 1[^\n]*\n", "", "feature_tracker.opencv_threads"},
};

TEST(TrackerConfig, RefusesBadValuesNamingTheKey) {
  for (const BadValue& b : kBadValues) {
    SCOPED_TRACE(b.key);
    expectRefusal(mutated(b.pattern, b.replacement), b.key);
  }
}

TEST(TrackerConfig, LoadsAndChecksTheStereoPolicyKeys) {
  const TrackerConfig c = TrackerConfig::load(kConfig);
  EXPECT_TRUE(c.stereo_gain_compensation);
  EXPECT_EQ(c.max_mono_frames, 3);
  EXPECT_TRUE(c.stereo_aware_detection);
  expectRefusal(mutated("max_mono_frames: 3", "max_mono_frames: -1"), "feature_tracker.max_mono_frames");
  expectRefusal(mutated("stereo_aware_detection: true", "stereo_aware_detection: maybe"),
                "feature_tracker.stereo_aware_detection");
  expectRefusal(mutated("  stereo_gain_compensation: true[^\n]*\n", ""), "feature_tracker.stereo_gain_compensation");
}

TEST(TrackerConfig, LoadsAndChecksTheSpeedKeys) {
  const TrackerConfig c = TrackerConfig::load(kConfig);
  EXPECT_EQ(c.detection_level, 1);
  EXPECT_FALSE(c.stereo_flow_back);
  EXPECT_EQ(c.klt_window, 11);
  expectRefusal(mutated("detection_level: 1", "detection_level: -1"), "feature_tracker.detection_level");
  expectRefusal(mutated("detection_level: 1", "detection_level: 3"), "feature_tracker.detection_level");
  // A level above the pyramid's top cannot be served from the KLT pyramid.
  expectRefusal(mutated("klt_pyramid_levels: 3", "klt_pyramid_levels: 0"), "feature_tracker.detection_level");
  expectRefusal(mutated("  detection_level: 1[^\n]*\n", ""), "feature_tracker.detection_level");
  expectRefusal(mutated("stereo_flow_back: false", "stereo_flow_back: 2"), "feature_tracker.stereo_flow_back");
  expectRefusal(mutated("  stereo_flow_back: false[^\n]*\n", ""), "feature_tracker.stereo_flow_back");
}

TEST(TrackerConfig, LoadsAndChecksThePyramidLevelKeys) {
  const TrackerConfig c = TrackerConfig::load(kConfig);
  EXPECT_EQ(c.klt_pyramid_levels, 3);
  EXPECT_EQ(c.klt_pyramid_levels_predicted, 2);
  EXPECT_EQ(c.stereo_pyramid_levels, 3);
  // Both are served from the left pyramid, so neither may exceed its top level.
  expectRefusal(mutated("klt_pyramid_levels_predicted: 2", "klt_pyramid_levels_predicted: 4"),
                "feature_tracker.klt_pyramid_levels_predicted");
  expectRefusal(mutated("stereo_pyramid_levels: 3", "stereo_pyramid_levels: -1"),
                "feature_tracker.stereo_pyramid_levels");
  expectRefusal(mutated("  stereo_pyramid_levels: 3[^\n]*\n", ""), "feature_tracker.stereo_pyramid_levels");
}

// image_bit_depth [bits] of mono16 images and the top-level max_stamp_jump [s] (refusals in kBadValues).
TEST(TrackerConfig, LoadsTheFaultKeys) {
  EXPECT_EQ(TrackerConfig::load(kConfig).image_bit_depth, 16);
  EXPECT_EQ(TrackerConfig::load(kConfig).max_queued_pairs, 10);
  EXPECT_EQ(TrackerConfig::load(kConfig).opencv_threads, 1);
  EXPECT_DOUBLE_EQ(TrackerConfig::load(kConfig).max_stamp_jump, 5.0);
  EXPECT_EQ(TrackerConfig::load(mutated("image_bit_depth: 16", "image_bit_depth: 12")).image_bit_depth, 12);
}
