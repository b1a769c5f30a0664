// IMU-rate propagation (paper 3.1) along an analytic trajectory, reset with re-application of buffered
// samples, and rejected samples.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "vins_estimator/math_utils.h"
#include "vins_estimator/propagator.h"
#include "lissajous_truth.h"

namespace vins_estimator {
namespace {

using vins_test::kGravity;
using vins_test::Truth;
using vins_test::truthAt;

// Biased IMU readings of the trajectory.
const Eigen::Vector3d kBa(0.05, -0.03, 0.08), kBg(0.004, -0.002, 0.003);
Eigen::Vector3d accAt(double t) { return vins_test::trueAccAt(t) + kBa; }
Eigen::Vector3d gyrAt(double t) { return vins_test::trueGyrAt(t) + kBg; }
int64_t ns(double t) { return static_cast<int64_t>(std::llround(t * 1e9)); }

NavState truthState(double t) {
  const Truth s = truthAt(t);
  NavState x;
  x.t_ns = ns(t);
  x.p = s.p;
  x.v = s.v;
  x.q = s.q;
  x.b_a = kBa;
  x.b_g = kBg;
  return x;
}

struct Errors {
  double p, v, q_deg;
};
Errors errorsAt(const NavState& x, double t) {
  const Truth s = truthAt(t);
  return {(x.p - s.p).norm(), (x.v - s.v).norm(), logQ(s.q.inverse() * x.q).norm() * 180.0 / M_PI};
}

TEST(ImuPropagator, FollowsTheAnalyticTrajectoryOver100ms) {
  ImuPropagator prop(kGravity);
  const double t0 = 1.0, dt = 0.005;
  prop.addImu(ns(t0), accAt(t0), gyrAt(t0));
  prop.reset(truthState(t0));
  for (int k = 1; k <= 20; ++k) {
    const double t = t0 + k * dt;
    prop.addImu(ns(t), accAt(t), gyrAt(t));
    EXPECT_EQ(prop.state().t_ns, ns(t));
  }
  const Errors e = errorsAt(prop.state(), t0 + 0.1);
  std::printf("0.1 s at 200 Hz: |dp| %.2e m, |dv| %.2e m/s, |dq| %.2e deg\n", e.p, e.v, e.q_deg);
  EXPECT_LT(e.p, 1e-4);
  EXPECT_LT(e.v, 1e-3);
  EXPECT_LT(e.q_deg, 1e-3);
  // Without the bias correction the error would be far larger: the bias terms are applied.
  EXPECT_GT(0.5 * kBa.norm() * 0.01, 10 * e.p);
}

TEST(ImuPropagator, ResetReappliesBufferedSamplesAfterTheState) {
  ImuPropagator prop(kGravity);
  const double t0 = 2.0, dt = 0.005;
  for (int k = 0; k <= 40; ++k) prop.addImu(ns(t0 + k * dt), accAt(t0 + k * dt), gyrAt(t0 + k * dt));
  EXPECT_FALSE(prop.initialized());
  // Optimized state at t0 + 0.0925 s: between two samples (interpolated), 0.1075 s before the newest one.
  const double t_state = t0 + 0.0925;
  prop.reset(truthState(t_state));
  EXPECT_TRUE(prop.initialized());
  EXPECT_EQ(prop.state().t_ns, ns(t0 + 0.2));
  const Errors e = errorsAt(prop.state(), t0 + 0.2);
  std::printf("after reset (0.1075 s re-applied): |dp| %.2e m, |dv| %.2e m/s, |dq| %.2e deg\n", e.p, e.v, e.q_deg);
  EXPECT_LT(e.p, 2e-4);
  EXPECT_LT(e.v, 2e-3);
  EXPECT_LT(e.q_deg, 2e-3);
  // New samples keep propagating from there.
  prop.addImu(ns(t0 + 0.205), accAt(t0 + 0.205), gyrAt(t0 + 0.205));
  EXPECT_LT(errorsAt(prop.state(), t0 + 0.205).p, 2e-4);
}

TEST(ImuPropagator, ResetNewerThanAllSamplesWaitsForTheNextOne) {
  ImuPropagator prop(kGravity);
  prop.reset(truthState(3.0));  // empty buffer
  EXPECT_EQ(prop.state().t_ns, ns(3.0));
  for (int k = 1; k <= 20; ++k) prop.addImu(ns(3.0 + k * 0.005), accAt(3.0 + k * 0.005), gyrAt(3.0 + k * 0.005));
  const Errors e = errorsAt(prop.state(), 3.1);
  EXPECT_LT(e.p, 1e-3);  // first step holds the first sample back to the state's stamp
  EXPECT_LT(e.q_deg, 0.05);
}

TEST(ImuPropagator, RejectsNonFiniteAndOutOfOrderSamples) {
  ImuPropagator prop(kGravity);
  prop.addImu(ns(1.0), accAt(1.0), gyrAt(1.0));
  prop.reset(truthState(1.0));
  prop.addImu(ns(1.005), Eigen::Vector3d(NAN, 0, 0), gyrAt(1.005));
  prop.addImu(ns(1.0), accAt(1.0), gyrAt(1.0));  // duplicate stamp
  EXPECT_EQ(prop.rejectedSamples(), 2);
  EXPECT_EQ(prop.bufferedSamples(), 1u);
  EXPECT_EQ(prop.state().t_ns, ns(1.0));
  prop.addImu(ns(1.005), accAt(1.005), gyrAt(1.005));
  EXPECT_TRUE(prop.state().p.allFinite());
  EXPECT_LT(errorsAt(prop.state(), 1.005).p, 1e-5);
  prop.clear();
  EXPECT_FALSE(prop.initialized());
  EXPECT_EQ(prop.bufferedSamples(), 0u);
}

// Faults (issue 15): no window update for camera_timeout marks the output stale and its covariance (none given:
// pose_covariance off) becomes the dead-reckoning growth from zero; the next update ends it. An IMU hole beyond
// the IMU timeout stops the output.
TEST(ImuPropagator, StaleWithoutWindowUpdatesCovarianceGrowsAndAHoleStopsTheOutput) {
  vins_core::ImuNoise n;
  n.acc_n = 2e-3;
  n.gyr_n = 1.7e-4;
  n.acc_w = 3e-3;
  n.gyr_w = 2e-5;
  ImuPropagator p(Eigen::Vector3d(0, 0, 9.81));
  p.setNoise(n);
  p.setFaultLimits(0.2, 0.2);
  NavState s;
  s.t_ns = 0;
  p.reset(s);
  const Eigen::Vector3d acc(0, 0, 9.81), gyr(0, 0, 0);
  double sigma_at_300 = 0;
  for (int t = 5; t <= 1000; t += 5) {
    p.addImu(t * 1000000LL, acc, gyr);
    if (t == 150) {
      EXPECT_FALSE(p.stale());
      EXPECT_FALSE(p.covariance().valid);  // not stale: unknown, as before
    }
    if (t == 300) sigma_at_300 = std::sqrt(p.covariance().P.topLeftCorner<3, 3>().trace());
  }
  EXPECT_TRUE(p.stale());
  ASSERT_TRUE(p.covariance().valid);
  const double sigma_at_1000 = std::sqrt(p.covariance().P.topLeftCorner<3, 3>().trace());
  std::printf("stale output: position sigma %.2e m at 0.3 s, %.2e m at 1.0 s\n", sigma_at_300, sigma_at_1000);
  EXPECT_GT(sigma_at_300, 0.0);
  EXPECT_GT(sigma_at_1000, 3.0 * sigma_at_300);  // grows (~t^1.5 for white acceleration noise)
  auto ev = p.takeEvents();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].event, "stale_output");
  EXPECT_EQ(ev[0].stamp_ns, 205 * 1000000LL);
  s.t_ns = 1000 * 1000000LL;
  p.reset(s);
  EXPECT_FALSE(p.stale());
  EXPECT_FALSE(p.covariance().valid);
  ev = p.takeEvents();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].event, "stale_output_end");
  p.addImu(1500 * 1000000LL, acc, gyr);  // 0.5 s hole
  EXPECT_FALSE(p.initialized());
  EXPECT_EQ(p.takeEvents().at(0).event, "propagation_stopped");
}

// A back end far behind (its states older than camera_timeout by the time they arrive) keeps one stale episode
// going instead of ending and restarting it at every update; catching up ends it.
TEST(ImuPropagator, UpdatesStillBehindTheImuContinueTheStaleEpisode) {
  ImuPropagator p(Eigen::Vector3d(0, 0, 9.81));
  p.setFaultLimits(0.2, 0.2);
  NavState s;
  p.reset(s);
  const Eigen::Vector3d acc(0, 0, 9.81), gyr(0, 0, 0);
  for (int t = 5; t <= 1000; t += 5) {
    p.addImu(t * 1000000LL, acc, gyr);
    if (t % 50 == 0 && t >= 300) {  // an update every 50 ms, for the state 300 ms before the newest IMU
      s.t_ns = (t - 300) * 1000000LL;
      p.reset(s);
      EXPECT_TRUE(p.stale()) << t;
    }
  }
  s.t_ns = 990 * 1000000LL;  // caught up
  p.reset(s);
  EXPECT_FALSE(p.stale());
  const auto ev = p.takeEvents();
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0].event, "stale_output");
  EXPECT_EQ(ev[1].event, "stale_output_end");
  EXPECT_EQ(p.staleEpisodes(), 1);
}

}  // namespace
}  // namespace vins_estimator
