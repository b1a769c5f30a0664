// Camera clock jumps in the front end (issue 15, vins_core/stamp_jump.h): a stereo pair 10 s before the previous
// one (a restarted bag) or 30 s after it clears the tracks and restarts tracking instead of being refused; a pair
// 0.1 s back is still refused as out of order. Also the IMU gate and the stereo pairer of the ROS shell.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "feature_tracker/input_guard.h"
#include "feature_tracker/tracker.h"
#include "test_util.h"

using namespace feature_tracker;

namespace {

// A textured scene seen by a camera moving 1 px per frame to the right; the right image 20 px of disparity.
struct Scene {
  cv::Mat texture;
  Scene() {
    cv::Mat t(600, 1000, CV_8UC1);
    cv::RNG rng(7);
    rng.fill(t, cv::RNG::UNIFORM, 0, 255);
    cv::GaussianBlur(t, texture, cv::Size(9, 9), 2.5);
  }
  cv::Mat view(int x) const { return texture(cv::Rect(x, 60, 752, 480)).clone(); }
};

int64_t ns(double s) { return static_cast<int64_t>(s * 1e9); }

}  // namespace

TEST(TrackerClockJump, JumpBackAndForwardClearTheTracksAndTrackingGoesOn) {
  TrackerConfig cfg = ft_test::eurocConfig();
  cfg.use_imu_prediction = false;
  cfg.max_mono_frames = 0;  // the synthetic right view is not on the EuRoC epipolar lines: keep temporal tracks
  StereoTracker tr(cfg);
  const Scene scene;
  double t = 100.0;
  int x = 100;
  auto step = [&](double stamp) {
    const vins_core::FeatureFrame f = tr.track(ns(stamp), scene.view(x), scene.view(x + 20));
    ++x;
    return f;
  };
  for (int i = 0; i < 10; ++i, t += 0.05) step(t);
  const int before = tr.lastStats().tracked;
  ASSERT_GT(before, 50);
  EXPECT_EQ(tr.clockJumps(), 0);

  // Back 10 s: tracks cleared (nothing to track from), new corners detected, no refusal.
  const double back = t - 0.05 - 10.0;
  ASSERT_NO_THROW(step(back));
  EXPECT_EQ(tr.clockJumps(), 1);
  EXPECT_NE(tr.lastClockJump().find("stamp jumped back by 10 s"), std::string::npos) << tr.lastClockJump();
  EXPECT_EQ(tr.lastStats().prev_features, 0);
  EXPECT_EQ(tr.lastStats().tracked, 0);
  EXPECT_GT(tr.lastStats().detected, 50);
  // The next frames track again.
  t = back + 0.05;
  for (int i = 0; i < 3; ++i, t += 0.05) ASSERT_NO_THROW(step(t));
  const int after_back = tr.lastStats().tracked;
  EXPECT_GT(after_back, 50);
  // 0.1 s back: out of order, refused, no reset.
  EXPECT_THROW(step(t - 0.15), ImageError);
  EXPECT_EQ(tr.clockJumps(), 1);

  // Forward 30 s (> max_stamp_jump 5 s).
  const double fwd = t - 0.05 + 30.0;
  ASSERT_NO_THROW(step(fwd));
  EXPECT_EQ(tr.clockJumps(), 2);
  EXPECT_NE(tr.lastClockJump().find("stamp jumped forward by 30 s"), std::string::npos) << tr.lastClockJump();
  EXPECT_EQ(tr.lastStats().tracked, 0);
  ASSERT_NO_THROW(step(fwd + 0.05));
  const int after_fwd = tr.lastStats().tracked;
  EXPECT_GT(after_fwd, 50);
  // 4 s forward (< 5 s) is a gap, not a jump: tracks kept.
  ASSERT_NO_THROW(step(fwd + 4.05));
  EXPECT_EQ(tr.clockJumps(), 2);
  EXPECT_GT(tr.lastStats().tracked, 50);
  std::printf("tracked before the jumps %d, 3 frames after the jump back %d, 1 frame after the jump forward %d\n",
              before, after_back, after_fwd);
}

TEST(TrackerClockJump, ImuGateAndPairerStartTheNewTimeline) {
  ImuGate g(ns(0.05));
  const Eigen::Vector3d w(0, 0, 0.1);
  EXPECT_TRUE(g.accepted(g.check(ns(20.0), w)));
  EXPECT_EQ(g.check(ns(19.9), w), ImuGate::Verdict::kOutOfOrder);  // 0.1 s back
  const ImuGate::Verdict v = g.check(ns(10.0), w);                   // 10 s back
  EXPECT_EQ(v, ImuGate::Verdict::kClockJumpBack);
  EXPECT_TRUE(g.accepted(v));
  EXPECT_NE(g.describe(v, "/imu0").find("jumped back by 10 s"), std::string::npos) << g.describe(v, "/imu0");
  EXPECT_EQ(g.check(ns(10.005), w), ImuGate::Verdict::kAccepted);
  EXPECT_EQ(g.clockJumps(), 1);

  StereoPairer<int> p(ns(0.003));
  const std::string names[2] = {"left", "right"};
  std::vector<std::string> notes;
  EXPECT_EQ(p.push(0, ns(20.0), 1, names, &notes).size(), 0u);
  EXPECT_EQ(p.push(1, ns(20.0), 1, names, &notes).size(), 1u);
  EXPECT_EQ(p.push(0, ns(20.05), 2, names, &notes).size(), 0u);  // right of 20.05 never comes
  // Restart 10 s back: the queued left image of the old timeline goes, the new pair pairs.
  EXPECT_EQ(p.push(1, ns(10.0), 3, names, &notes).size(), 0u);
  const auto pairs = p.push(0, ns(10.0), 3, names, &notes);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].stamp_ns, ns(10.0));
  EXPECT_EQ(p.outOfOrder(), 0);
  EXPECT_EQ(p.queued(0) + p.queued(1), 0u);
}
