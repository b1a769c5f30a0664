// FrameGate (frame_gate.h): pairs wait for the IMU past their stamp and for the bias of the previous pair, in order,
// and a stalled input releases them after max_wait, counted.
#include <gtest/gtest.h>

#include "feature_tracker/frame_gate.h"

#include <vector>

using feature_tracker::FrameGate;

namespace {
constexpr int64_t kMs = 1000000;

// One gate (max_wait 0.1 s, waiting for the bias) and what next() releases.
class FrameGateTest : public ::testing::Test {
 protected:
  FrameGate<int> g{0.1, true};
  int64_t t = 0;
  int item = 0;
  bool late = false;
};
}  // namespace

TEST_F(FrameGateTest, WaitsForTheImuPastTheStampThenForThePreviousPairsBias) {
  g.push(50 * kMs, 1, 0.0);
  EXPECT_FALSE(g.next(0.0, &t, &item, &late));  // no IMU yet
  g.onImu(50 * kMs);
  EXPECT_FALSE(g.next(0.0, &t, &item, &late));  // IMU at the stamp, not past it
  g.onImu(55 * kMs);
  ASSERT_TRUE(g.next(0.0, &t, &item, &late));
  EXPECT_EQ(t, 50 * kMs);
  EXPECT_EQ(item, 1);
  EXPECT_FALSE(late);
  g.onTracked(t);
  // Before the estimator publishes any bias there is nothing to wait for.
  g.push(100 * kMs, 2, 0.01);
  g.onImu(105 * kMs);
  ASSERT_TRUE(g.next(0.01, &t, &item, &late));
  g.onTracked(t);
  // Once it does, pair 3 waits for the bias of pair 2 (stamp 100 ms); an older bias is not enough.
  g.onBias(50 * kMs);
  g.push(150 * kMs, 3, 0.02);
  g.onImu(155 * kMs);
  EXPECT_FALSE(g.next(0.03, &t, &item, &late));
  g.onBias(100 * kMs);
  ASSERT_TRUE(g.next(0.03, &t, &item, &late));
  EXPECT_EQ(item, 3);
  EXPECT_FALSE(late);
  EXPECT_EQ(g.timeouts(), 0);
}

TEST_F(FrameGateTest, StalledInputsReleaseThePairsInOrderAfterMaxWaitAndCountThem) {
  g.push(50 * kMs, 1, 0.0);
  g.push(100 * kMs, 2, 0.05);
  EXPECT_FALSE(g.next(0.09, &t, &item, &late));  // no IMU at all, still within max_wait
  ASSERT_TRUE(g.next(0.11, &t, &item, &late));
  EXPECT_TRUE(late);
  EXPECT_EQ(item, 1);
  EXPECT_FALSE(g.next(0.12, &t, &item, &late));  // the second waits its own time
  ASSERT_TRUE(g.next(0.16, &t, &item, &late));
  EXPECT_EQ(item, 2);
  EXPECT_EQ(g.timeouts(), 2);
  EXPECT_EQ(g.held(), 0u);
  // Prediction off: no wait for the IMU.
  FrameGate<int> off(0.1, false);
  off.push(50 * kMs, 7, 0.0);
  ASSERT_TRUE(off.next(0.0, &t, &item, &late));
  EXPECT_FALSE(late);
}

// The IMU clock jumps back 10 s (a restarted bag): the held pair of the old timeline goes, the new one waits for
// the new IMU past its stamp, and no wait for a bias of the old timeline.
TEST_F(FrameGateTest, ClockJumpDropsTheOldTimelinesPairs) {
  g.onImu(20000 * kMs);
  g.onBias(19950 * kMs);
  g.push(20050 * kMs, 1, 0.0);  // its IMU never comes: the clock restarts
  g.push(10000 * kMs, 2, 0.0);  // the camera restarted first
  EXPECT_EQ(g.onClockJump(9990 * kMs, 500 * kMs), 1u);
  EXPECT_EQ(g.held(), 1u);
  EXPECT_FALSE(g.next(0.0, &t, &item, &late));  // IMU at 9.99 s, not past 10 s
  g.onImu(10005 * kMs);
  ASSERT_TRUE(g.next(0.0, &t, &item, &late));
  EXPECT_EQ(item, 2);
  EXPECT_FALSE(late);
}

// Bounded (issue 15): a pair pushed while max_held wait drops the oldest one, counted; a full queue releases its
// oldest pair without waiting for IMU or bias; the rest keep their order.
TEST(FrameGateBound, FullQueueDropsTheOldestOnPushAndReleasesItWithoutWaiting) {
  FrameGate<int> g(0.1, true, 3);
  int64_t dropped = 0, t = 0;
  int item = 0;
  bool late = false;
  for (int k = 1; k <= 3; ++k) EXPECT_TRUE(g.push(k * 50 * kMs, k, 0.0, &dropped));
  EXPECT_FALSE(g.push(200 * kMs, 4, 0.0, &dropped));
  EXPECT_EQ(dropped, 50 * kMs);
  EXPECT_FALSE(g.push(250 * kMs, 5, 0.0, &dropped));
  EXPECT_EQ(dropped, 100 * kMs);
  EXPECT_EQ(g.held(), 3u);
  EXPECT_EQ(g.overflows(), 2);
  // Full: the oldest pair stops waiting for the bias (none will come for a dropped one) and goes at once, late.
  g.onBias(0);
  g.onTracked(10 * kMs);  // a tracked pair whose bias never arrives
  ASSERT_TRUE(g.next(0.0, &t, &item, &late));
  EXPECT_EQ(item, 3);
  EXPECT_TRUE(late);
  EXPECT_FALSE(g.next(0.0, &t, &item, &late));  // 2 held: they wait again, up to max_wait
  ASSERT_TRUE(g.next(0.2, &t, &item, &late));
  EXPECT_EQ(item, 4);
  g.push(300 * kMs, 6, 0.2, &dropped);
  g.onImu(1000 * kMs);
  g.onBias(1000 * kMs);
  std::vector<int> out;
  while (g.next(0.0, &t, &item, &late)) {
    out.push_back(item);
    g.onTracked(t);
  }
  EXPECT_EQ(out, (std::vector<int>{5, 6}));
  EXPECT_EQ(g.timeouts(), 2);
}
