// The feature-gap bridge (feature_gap.h): dead reckoning from the newest window state, the gap's IMU handed to the
// interval that ends at the next usable frame, and the limit.
#include <gtest/gtest.h>

#include "vins_estimator/feature_gap.h"

using vins_core::ImuSample;
using vins_estimator::FeatureGapBridge;
using vins_estimator::NavState;

namespace {

std::vector<ImuSample> samples(int64_t from_ns, int64_t to_ns, const Eigen::Vector3d& acc) {
  std::vector<ImuSample> out;
  for (int64_t t = from_ns; t <= to_ns; t += 5'000'000) out.push_back({t, acc, Eigen::Vector3d::Zero()});
  return out;
}

}  // namespace

TEST(FeatureGapBridge, DeadReckonsAndHandsOverTheGapImu) {
  const double g = 9.81;
  FeatureGapBridge b(g, 2.0);
  NavState newest;
  newest.t_ns = 1'000'000'000;
  newest.v = Eigen::Vector3d(1.0, 0.0, 0.0);
  // 1 m/s^2 forward on top of gravity, at rest attitude: accelerometer reads a + g.
  const Eigen::Vector3d acc(1.0, 0.0, g);
  bool started = false;
  ASSERT_TRUE(b.bridge(newest, 1'050'000'000, samples(1'005'000'000, 1'055'000'000, acc), &started));
  EXPECT_TRUE(started && b.active());
  ASSERT_TRUE(b.bridge(newest, 2'000'000'000, samples(1'055'000'000, 2'005'000'000, acc), &started));
  EXPECT_FALSE(started);
  EXPECT_EQ(b.frames(), 2);
  // After about 1 s: v = 1 + 1 * t, p = t + t^2 / 2 (the first sample after the stamp starts the propagation).
  const double t = (b.state().t_ns - newest.t_ns) * 1e-9;
  EXPECT_NEAR(t, 1.0, 1e-9);
  EXPECT_NEAR(b.state().v.x(), 1.0 + t, 0.01);
  EXPECT_NEAR(b.state().p.x(), t + 0.5 * t * t, 0.02);

  const auto all = b.close(samples(2'005'000'000, 2'060'000'000, acc));
  EXPECT_FALSE(b.active());
  ASSERT_FALSE(all.empty());
  EXPECT_EQ(all.front().t_ns, 1'005'000'000);  // everything after the newest window frame, once, in order
  EXPECT_EQ(all.back().t_ns, 2'060'000'000);
  for (size_t i = 1; i < all.size(); ++i) EXPECT_GT(all[i].t_ns, all[i - 1].t_ns);
}

TEST(FeatureGapBridge, RefusesPastTheLimit) {
  FeatureGapBridge b(9.81, 2.0);
  NavState newest;
  newest.t_ns = 0;
  bool started = true;
  EXPECT_FALSE(b.bridge(newest, 2'100'000'000, samples(5'000'000, 2'100'000'000, Eigen::Vector3d(0, 0, 9.81)),
                        &started));
  EXPECT_FALSE(started);
  EXPECT_FALSE(b.active());
}
