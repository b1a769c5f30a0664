// ImuIntervalBuffer (imu_interval.h): the start sample of a window, the preintegrated interval up to the frame
// stamp (last sample interpolated to it), and the refusals and events: non-finite samples, a long interval, samples
// that end before the stamp, a gap.
#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <vector>

#include "vins_estimator/imu_interval.h"
#include "sim_helpers.h"

using vins_core::ImuSample;
using vins_estimator::EventLog;
using vins_estimator::ImuIntervalBuffer;

namespace {

constexpr int64_t kMs = 1'000'000;

// The simulator's IMU noise (sim_helpers.h).
vins_core::ImuNoise noise() { return vins_sim::imuNoise(vins_sim::SimOptions()); }

// 200 Hz samples in [t0, t1] with acceleration a (x) and yaw rate w.
std::vector<ImuSample> samples(int64_t t0, int64_t t1, double a, double w) {
  std::vector<ImuSample> out;
  for (int64_t t = t0; t <= t1; t += 5 * kMs) {
    ImuSample s;
    s.t_ns = t;
    s.acc = Eigen::Vector3d(a, 0, 9.81);
    s.gyr = Eigen::Vector3d(0, 0, w);
    out.push_back(s);
  }
  return out;
}

}  // namespace

TEST(ImuIntervalBuffer, IntegratesUpToTheStampInterpolatingTheLastSample) {
  ImuIntervalBuffer b(noise());
  std::string why;
  ASSERT_TRUE(b.open(1000 * kMs, samples(990 * kMs, 1000 * kMs, 1.0, 0.0), &why)) << why;
  EXPECT_TRUE(b.hasStart());
  EventLog events;
  // Samples to 1052 ms, one past the 1050 ms stamp at 1055 ms: the interval ends exactly at the stamp.
  auto pre = b.integrate(1050 * kMs, samples(1005 * kMs, 1055 * kMs, 1.0, 0.0), Eigen::Vector3d::Zero(),
                         Eigen::Vector3d::Zero(), &events, &why);
  ASSERT_TRUE(pre) << why;
  EXPECT_NEAR(pre->sum_dt, 0.05, 1e-12);
  EXPECT_NEAR(pre->delta_v.x(), 0.05, 1e-9);  // constant 1 m/s^2 along x for 50 ms (eq. 22)
  EXPECT_TRUE(events.take().empty());
  EXPECT_EQ(b.gaps(), 0);
}

TEST(ImuIntervalBuffer, RefusesNonFiniteSamplesAndLongIntervals) {
  ImuIntervalBuffer b(noise());
  std::string why;
  auto bad = samples(990 * kMs, 1000 * kMs, 1.0, 0.0);
  bad[1].acc.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(b.open(1000 * kMs, bad, &why));
  EXPECT_EQ(why, "non-finite IMU sample");
  ASSERT_TRUE(b.open(1000 * kMs, samples(990 * kMs, 1000 * kMs, 0.0, 0.0), &why));
  EventLog events;
  EXPECT_FALSE(b.integrate(1600 * kMs, samples(1005 * kMs, 1600 * kMs, 0.0, 0.0), Eigen::Vector3d::Zero(),
                           Eigen::Vector3d::Zero(), &events, &why));
  EXPECT_NE(why.find("IMU interval of 0.6 s"), std::string::npos) << why;
  // The start moved to the refused frame's stamp: the next 50 ms integrate again.
  EXPECT_TRUE(b.integrate(1650 * kMs, samples(1605 * kMs, 1655 * kMs, 0.0, 0.0), Eigen::Vector3d::Zero(),
                          Eigen::Vector3d::Zero(), &events, &why));
}

TEST(ImuIntervalBuffer, ReportsSamplesEndingEarlyAndGaps) {
  ImuIntervalBuffer b(noise());
  std::string why;
  ASSERT_TRUE(b.open(1000 * kMs, samples(1000 * kMs, 1000 * kMs, 0.0, 0.0), &why));
  EventLog events;
  // Only up to 1030 ms for a 1050 ms frame: the last sample is held to the stamp.
  auto pre = b.integrate(1050 * kMs, samples(1005 * kMs, 1030 * kMs, 0.0, 0.0), Eigen::Vector3d::Zero(),
                         Eigen::Vector3d::Zero(), &events, &why);
  ASSERT_TRUE(pre);
  EXPECT_NEAR(pre->sum_dt, 0.05, 1e-12);
  auto ev = events.take();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].event, "imu_short");
  // A 100 ms hole inside the next interval.
  auto holed = samples(1055 * kMs, 1060 * kMs, 0.0, 0.0);
  const auto tail = samples(1160 * kMs, 1205 * kMs, 0.0, 0.0);
  holed.insert(holed.end(), tail.begin(), tail.end());
  ASSERT_TRUE(b.integrate(1200 * kMs, holed, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), &events, &why));
  EXPECT_EQ(b.gaps(), 1);
  ev = events.take();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].event, "imu_gap");
}
