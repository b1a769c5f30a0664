// The bad-input decisions of the ROS shell (input_guard.h, issue 4 "Bad input"): each bad input is fed in, and the
// counter and the message are checked; then an IMU gap on the real excerpt is tracked without prediction.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "vins_core/asl_reader.h"
#include "feature_tracker/input_guard.h"
#include "feature_tracker/tracker.h"
#include "test_util.h"

using namespace feature_tracker;
using namespace vins_core;

namespace {

bool contains(const std::string& s, const std::string& words) { return s.find(words) != std::string::npos; }

const std::string kNames[2] = {"/cam0/image_raw", "/cam1/image_raw"};

}  // namespace

TEST(StereoPairer, PairsWithinTheToleranceAndCountsWhatCannotBePaired) {
  StereoPairer<int> p(3'000'000);
  std::vector<std::string> notes;
  EXPECT_TRUE(p.push(0, 100'000'000, 1, kNames, &notes).empty());
  auto pairs = p.push(1, 102'000'000, 2, kNames, &notes);  // 2 ms apart: a pair
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].stamp_ns, 100'000'000);
  EXPECT_EQ(pairs[0].left, 1);
  EXPECT_EQ(pairs[0].right, 2);
  EXPECT_TRUE(notes.empty());
  // Left at 150 ms, right at 160 ms (a dropped right frame at 150): the left one can never be paired.
  p.push(0, 150'000'000, 3, kNames, &notes);
  pairs = p.push(1, 160'000'000, 4, kNames, &notes);
  EXPECT_TRUE(pairs.empty());
  EXPECT_EQ(p.unpaired(), 1);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_TRUE(contains(notes[0], "/cam0/image_raw: image at 150000000 ns has no partner on /cam1/image_raw"))
      << notes[0];
  // The right one waits for its partner and pairs with it.
  pairs = p.push(0, 161'000'000, 5, kNames, &notes);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].left, 5);
  EXPECT_EQ(pairs[0].right, 4);
  // An image not after its stream's previous one is skipped and counted, nothing else changes.
  notes.clear();
  EXPECT_TRUE(p.push(1, 160'000'000, 6, kNames, &notes).empty());
  EXPECT_EQ(p.outOfOrder(), 1);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_TRUE(contains(notes[0], "/cam1/image_raw: image stamp 160000000 ns is not after")) << notes[0];
  EXPECT_EQ(p.queued(0) + p.queued(1), 0u);
}

TEST(StereoPairer, AStoppedStreamDoesNotGrowTheOtherQueue) {
  StereoPairer<int> p(3'000'000, 30);
  std::vector<std::string> notes;
  for (int k = 0; k < 40; ++k) p.push(0, 50'000'000LL * (k + 1), k, kNames, &notes);
  EXPECT_EQ(p.queued(0), 30u);
  EXPECT_EQ(p.unpaired(), 10);
  ASSERT_EQ(notes.size(), 10u);
  EXPECT_TRUE(contains(notes[0], "no images on /cam1/image_raw")) << notes[0];
}

TEST(ImuGate, SkipsNonFiniteAndOutOfOrderSamplesAndCountsGaps) {
  ImuGate g(50'000'000);
  const Eigen::Vector3d w(0.1, 0.2, 0.3);
  EXPECT_EQ(g.check(1'000'000'000, w), ImuGate::Verdict::kAccepted);
  EXPECT_EQ(g.check(1'005'000'000, w), ImuGate::Verdict::kAccepted);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(g.check(1'010'000'000, Eigen::Vector3d(nan, 0, 0)), ImuGate::Verdict::kNonFinite);
  EXPECT_EQ(g.check(1'005'000'000, w), ImuGate::Verdict::kOutOfOrder);  // repeated
  EXPECT_EQ(g.check(1'001'000'000, w), ImuGate::Verdict::kOutOfOrder);  // backwards
  EXPECT_TRUE(contains(g.describe(ImuGate::Verdict::kOutOfOrder, "/imu0"), "/imu0: sample not after"));
  EXPECT_EQ(g.check(1'015'000'000, w), ImuGate::Verdict::kAccepted);  // the NaN did not move the clock
  // 120 ms hole, limit 50 ms: accepted (the predictor refuses the frames across it) and counted.
  const ImuGate::Verdict v = g.check(1'135'000'000, w);
  EXPECT_EQ(v, ImuGate::Verdict::kAcceptedAfterGap);
  EXPECT_TRUE(g.accepted(v));
  EXPECT_TRUE(contains(g.describe(v, "/imu0"), "/imu0: gap of 120 ms")) << g.describe(v, "/imu0");
  EXPECT_EQ(g.nonFinite(), 1);
  EXPECT_EQ(g.outOfOrder(), 2);
  EXPECT_EQ(g.gaps(), 1);
  EXPECT_EQ(g.lastStampNs(), 1'135'000'000);
}

TEST(ImuWatch, WarnsOnceWhenNoImuArrivesButNotForALateFirstSample) {
  ImuWatch none(10);
  int warnings = 0;
  std::string first;
  for (int k = 0; k < 40; ++k) {
    const std::string w = none.onFrame(50'000'000LL * k, false, -1, "/imu0");
    if (!w.empty() && warnings++ == 0) first = w;
  }
  EXPECT_EQ(warnings, 1);
  EXPECT_TRUE(contains(first, "/imu0: no IMU sample received after 10 stereo pairs")) << first;
  EXPECT_EQ(none.framesWithoutPrediction(), 40);

  // IMU starting on the 5th pair (bag start-up): frames without prediction are counted, nothing is warned.
  ImuWatch late(10);
  for (int k = 0; k < 40; ++k) {
    const int64_t t = 50'000'000LL * k;
    EXPECT_TRUE(late.onFrame(t, k >= 5, k >= 4 ? t - 2'000'000 : -1, "/imu0").empty());
  }
  EXPECT_EQ(late.framesWithoutPrediction(), 5);
  EXPECT_FALSE(late.warned());

  // The IMU stops after 1 s: the warning gives its age.
  ImuWatch stopped(10);
  std::string w;
  for (int k = 0; k < 60 && w.empty(); ++k) {
    const int64_t t = 50'000'000LL * k;
    w = stopped.onFrame(t, t <= 1'000'000'000, std::min<int64_t>(t, 1'000'000'000), "/imu0");
  }
  // Missing from 1.55 s (older than 0.5 s), the 10th such pair is at 2.0 s: 1000 ms after the last sample.
  EXPECT_TRUE(contains(w, "/imu0: no IMU sample for 1000 ms after 10 stereo pairs")) << w;
}

TEST(RefusalLog, OneLinePerStreamEveryRefusalCounted) {
  RefusalLog log;
  const std::string a = log.refuse("/cam0/image_raw", "unsupported encoding 'yuv422'");
  EXPECT_TRUE(contains(a, "/cam0/image_raw: frame skipped: unsupported encoding 'yuv422'")) << a;
  EXPECT_TRUE(log.refuse("/cam0/image_raw", "unsupported encoding 'yuv422'").empty());
  EXPECT_TRUE(log.refuse("/cam0/image_raw", "image is 640x480").empty());
  const std::string b = log.refuse("/cam1/image_raw", "/cam1/image_raw: image is 640x480");  // checkImage's form
  EXPECT_EQ(b.find("/cam1/image_raw: frame skipped: image is 640x480"), 0u) << b;
  EXPECT_EQ(log.count(), 4);
  EXPECT_EQ(log.count("/cam0/image_raw"), 3);
  EXPECT_EQ(log.count("/cam1/image_raw"), 1);
}

// Real excerpt, IMU through the gate as the node feeds it, with a 150 ms hole cut out of the IMU stream: the frames
// across the hole are tracked without prediction (and counted), the others with it, and tracking goes on.
TEST(ImuGapOnRealFrames, FramesAcrossAGapAreTrackedWithoutPrediction) {
  const std::string root = ft_test::sharedDataDir() + "/euroc_micro";
  FT_REQUIRE_FILE(root + "/mav0/imu0/data.csv");
  const TrackerConfig cfg = TrackerConfig::load(std::string(VINS_SOURCE_DIR) + "/config/euroc/euroc_stereo_imu.yaml");
  const AslSequence seq = loadAslSequence(root);
  ASSERT_GE(seq.frames.size(), 12u);
  StereoTracker tracker(cfg);
  ImuGate gate(tracker.imuMaxGapNs());
  ImuWatch watch;
  const int64_t hole0 = seq.frames[5].stamp_ns - 20'000'000, hole1 = hole0 + 150'000'000;
  size_t imu_i = 0;
  std::vector<bool> used;
  for (size_t k = 0; k < 12; ++k) {
    const int64_t t = seq.frames[k].stamp_ns;
    while (imu_i < seq.imu.size() && seq.imu[imu_i].t_ns <= t + 10'000'000) {
      const auto& s = seq.imu[imu_i++];
      if (s.t_ns >= hole0 && s.t_ns < hole1) continue;
      if (gate.accepted(gate.check(s.t_ns, s.gyr))) tracker.addImu(s.t_ns, s.gyr);
    }
    const vins_core::FeatureFrame f =
        tracker.track(t, loadGray(seq.frames[k].left_path), loadGray(seq.frames[k].right_path));
    EXPECT_GT(f.features.size(), 100u) << "frame " << k;
    if (k > 0) {
      used.push_back(tracker.lastStats().prediction_used);
      EXPECT_TRUE(watch.onFrame(t, used.back(), gate.lastStampNs(), "/imu0").empty());
    }
  }
  EXPECT_EQ(gate.gaps(), 1);
  int without = 0;
  for (bool u : used) without += u ? 0 : 1;
  // The hole (150 ms at 20 Hz) covers 3 or 4 frame intervals; everything else is predicted.
  EXPECT_GE(without, 3);
  EXPECT_LE(without, 4);
  EXPECT_EQ(watch.framesWithoutPrediction(), without);
  EXPECT_TRUE(used.front());
  EXPECT_TRUE(used.back());
}
