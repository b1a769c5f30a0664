// The whole front end on the 95 real stereo pairs of euroc_micro (EuRoC V1_01_easy excerpt, near-static MAV):
// feature count, stereo ratio, epipolar residuals, track survival and id stability; and bad-input refusals.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "vins_core/asl_reader.h"
#include "feature_tracker/tracker.h"
#include "test_util.h"

using namespace feature_tracker;
using namespace vins_core;

namespace {

const std::string kConfig = std::string(VINS_SOURCE_DIR) + "/config/euroc/euroc_stereo_imu.yaml";

std::string microDir() { return ft_test::sharedDataDir() + "/euroc_micro"; }

// The estimator supplies the gyro bias at run time; here the ground-truth file's b_w stands in for it.
Eigen::Vector3d groundTruthGyroBias(const std::string& root) {
  std::ifstream f(root + "/mav0/state_groundtruth_estimate0/data.csv");
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string field;
    std::vector<double> v;
    while (std::getline(ss, field, ',')) v.push_back(std::stod(field));
    if (v.size() >= 14) return Eigen::Vector3d(v[11], v[12], v[13]);
  }
  return Eigen::Vector3d::Zero();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace

TEST(TrackerEuroc, RealStereoPairsMeetTheFrontEndTargets) {
  FT_REQUIRE_FILE(microDir() + "/mav0/cam0/data.csv");
  const TrackerConfig cfg = TrackerConfig::load(kConfig);
  const AslSequence seq = loadAslSequence(microDir());
  ASSERT_EQ(seq.frames.size(), 95u);
  StereoTracker tracker(cfg);
  tracker.setGyroBias(groundTruthGyroBias(microDir()));
  size_t imu_i = 0;
  long features = 0, stereo = 0, prev_total = 0, survived = 0;
  int frames_after_first = 0, predicted = 0;
  std::vector<double> epipolar;
  std::map<int, int> last_count;  // id -> track_count in the previous frame
  std::set<int> retired;          // ids that disappeared
  int max_id_seen = -1, id_errors = 0;
  for (size_t k = 0; k < seq.frames.size(); ++k) {
    const AslStereoFrame& fr = seq.frames[k];
    while (imu_i < seq.imu.size() && seq.imu[imu_i].t_ns <= fr.stamp_ns + 5'000'000) {
      tracker.addImu(seq.imu[imu_i].t_ns, seq.imu[imu_i].gyr);
      ++imu_i;
    }
    const vins_core::FeatureFrame f = tracker.track(fr.stamp_ns, loadGray(fr.left_path), loadGray(fr.right_path));
    const TrackingStats& s = tracker.lastStats();
    EXPECT_EQ(f.stamp_ns, fr.stamp_ns);
    std::map<int, int> count;
    for (const vins_core::FeaturePoint& p : f.features) {
      if (count.count(p.id)) ++id_errors;  // duplicate id within a frame
      count[p.id] = p.track_count;
      const auto it = last_count.find(p.id);
      if (it != last_count.end()) {
        if (p.track_count != it->second + 1) ++id_errors;
      } else {
        // A new id: never used before, larger than all earlier ids, first observation.
        if (retired.count(p.id) || p.id <= max_id_seen || p.track_count != 1) ++id_errors;
        max_id_seen = std::max(max_id_seen, p.id);
      }
      EXPECT_TRUE(p.left_norm.allFinite() && p.left_velocity.allFinite());
      EXPECT_DOUBLE_EQ(p.left_norm.z(), 1.0);
      if (p.has_right) {
        EXPECT_DOUBLE_EQ(p.right_norm.z(), 1.0);
      }
    }
    for (const auto& [id, c] : last_count)
      if (!count.count(id)) retired.insert(id);
    if (k > 0) {
      ++frames_after_first;
      features += static_cast<long>(f.features.size());
      stereo += tracker.lastTiming().num_stereo;
      // Survival by id: published in the previous frame and published again now (whatever removed it: KLT,
      // reverse check, RANSAC or the mono-track policy).
      prev_total += static_cast<long>(last_count.size());
      for (const auto& kv : last_count) survived += count.count(kv.first) ? 1 : 0;
      predicted += s.prediction_used ? 1 : 0;
      epipolar.insert(epipolar.end(), s.epipolar_px.begin(), s.epipolar_px.end());
    }
    last_count = count;
  }
  const double mean_features = double(features) / frames_after_first;
  const double stereo_ratio = double(stereo) / features;
  const double survival = double(survived) / prev_total;
  const double med_epi = median(epipolar);
  std::printf("[ measured ] %d frames after the first: %.1f features/frame, %.1f %% matched right, median epipolar "
              "residual %.3f px, %.1f %% of tracks survive frame to frame, %d id errors, %zu ids, prediction on "
              "%d frames\n",
              frames_after_first, mean_features, 100 * stereo_ratio, med_epi, 100 * survival, id_errors,
              static_cast<size_t>(max_id_seen + 1), predicted);
  EXPECT_GE(mean_features, 150.0);
  EXPECT_GE(stereo_ratio, 0.75);
  EXPECT_LE(med_epi, 0.5);
  EXPECT_GE(survival, 0.90);
  EXPECT_EQ(id_errors, 0);
  EXPECT_EQ(predicted, frames_after_first);  // the IMU covered every interval
}

TEST(TrackerEuroc, BadImagesAreRefusedWithTheReasonAndTrackingGoesOn) {
  FT_REQUIRE_FILE(microDir() + "/mav0/cam0/data.csv");
  const TrackerConfig cfg = TrackerConfig::load(kConfig);
  const AslSequence seq = loadAslSequence(microDir());
  StereoTracker tracker(cfg);
  const cv::Mat l0 = loadGray(seq.frames[0].left_path), r0 = loadGray(seq.frames[0].right_path);
  const vins_core::FeatureFrame f0 = tracker.track(seq.frames[0].stamp_ns, l0, r0);
  ASSERT_GT(f0.features.size(), 50u);
  auto expectRefusal = [&](int64_t stamp, const cv::Mat& l, const cv::Mat& r, const std::string& words) {
    try {
      tracker.track(stamp, l, r);
      ADD_FAILURE() << "accepted, expected refusal with '" << words << "'";
    } catch (const ImageError& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  const int64_t t1 = seq.frames[1].stamp_ns;
  cv::Mat rgb, wide, deep;
  cv::cvtColor(l0, rgb, cv::COLOR_GRAY2BGR);
  cv::resize(l0, wide, cv::Size(640, 480));
  l0.convertTo(deep, CV_16U, 256);
  expectRefusal(t1, cv::Mat(), r0, "left image (cam0): empty");
  expectRefusal(t1, l0, cv::Mat(), "right image (cam1): empty");
  expectRefusal(t1, rgb, r0, "mono8");
  expectRefusal(t1, l0, deep, "16U");
  expectRefusal(t1, wide, r0, "640x480");
  expectRefusal(seq.frames[0].stamp_ns, l0, r0, "not after the previous");
  // The state is untouched: the next good frame continues the same tracks.
  const vins_core::FeatureFrame f1 = tracker.track(t1, loadGray(seq.frames[1].left_path), loadGray(seq.frames[1].right_path));
  std::set<int> ids0;
  for (const auto& p : f0.features) ids0.insert(p.id);
  int continued = 0;
  for (const auto& p : f1.features) continued += ids0.count(p.id) && p.track_count == 2 ? 1 : 0;
  EXPECT_GT(continued, 0.9 * f0.features.size() - 20);
  EXPECT_FALSE(tracker.drawDebug().empty());
  EXPECT_EQ(tracker.drawDebug().cols, 2 * 752);
}

TEST(TrackerEuroc, LeavesTheCallersImagesUntouched) {
  FT_REQUIRE_FILE(microDir() + "/mav0/cam0/data.csv");
  TrackerConfig cfg = TrackerConfig::load(kConfig);
  cfg.equalize = true;  // both in-place hazards: CLAHE and the right-image gain
  const AslSequence seq = loadAslSequence(microDir());
  StereoTracker tracker(cfg);
  for (int k = 0; k < 2; ++k) {
    const cv::Mat l = loadGray(seq.frames[k].left_path), r = loadGray(seq.frames[k].right_path);
    const cv::Mat l_copy = l.clone(), r_copy = r.clone();
    tracker.track(seq.frames[k].stamp_ns, l, r);
    EXPECT_EQ(cv::norm(l, l_copy, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(r, r_copy, cv::NORM_INF), 0.0);
  }
  EXPECT_NE(tracker.lastStats().stereo_gain, 1.0);  // the gain path ran
}

// The pyramids are rebuilt in place frame after frame and the debug image is a view of the newest ones: it must show
// the latest pair, not an older buffer. Frame 2 is brightened by 40 grey levels to tell the frames apart.
TEST(TrackerEuroc, DebugImageShowsTheLatestFrame) {
  FT_REQUIRE_FILE(microDir() + "/mav0/cam0/data.csv");
  const TrackerConfig cfg = TrackerConfig::load(kConfig);
  const AslSequence seq = loadAslSequence(microDir());
  StereoTracker tracker(cfg);
  auto medianOf = [](const cv::Mat& gray) {
    std::vector<double> v;
    for (int r = 0; r < gray.rows; r += 4)
      for (int c = 0; c < gray.cols; c += 4) v.push_back(gray.at<uchar>(r, c));
    return median(v);
  };
  cv::Mat last_left;
  for (int k = 0; k < 4; ++k) {
    cv::Mat l = loadGray(seq.frames[k].left_path), r = loadGray(seq.frames[k].right_path);
    if (k == 2) l.convertTo(l, CV_8U, 1.0, 40.0);
    tracker.track(seq.frames[k].stamp_ns, l, r);
    cv::Mat dbg_gray;
    cv::cvtColor(tracker.drawDebug()(cv::Rect(0, 0, l.cols, l.rows)), dbg_gray, cv::COLOR_BGR2GRAY);
    // Overlays cover some pixels and shift the median by a few levels (4 measured), far less than the 40 added.
    EXPECT_NEAR(medianOf(dbg_gray), medianOf(l), 8.0) << "frame " << k;
    if (k == 2) {
      EXPECT_GT(medianOf(dbg_gray), medianOf(last_left) + 25.0);
    }
    last_left = l;
  }
}
