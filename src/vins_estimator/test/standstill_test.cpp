// Standstill (zero-velocity update): the factors' Jacobians against central differences, and the detector's
// decisions on still, rotating, translating and image-moving intervals.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "jacobian_check.h"
#include "vins_estimator/factors/zero_velocity_factor.h"
#include "vins_estimator/standstill.h"

namespace vins_estimator {
namespace {

using Block = std::vector<double>;

Block randomPose(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Quaterniond q = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
  return {n(rng), n(rng), n(rng), q.x(), q.y(), q.z(), q.w()};
}

TEST(StandstillFactors, JacobiansMatchCentralDifferences) {
  std::mt19937 rng(21);
  std::normal_distribution<double> n(0.0, 1.0);
  double worst_v = 0.0, worst_m = 0.0;
  for (int trial = 0; trial < 10; ++trial) {
    Block sb(9);
    for (double& x : sb) x = n(rng);
    const ZeroVelocityFactor zv(0.002);
    worst_v = std::max(worst_v, vins_test::maxRelativeJacobianError(zv, {sb}));
    // Two poses a small motion apart (the factor's working point) and two far apart.
    Block pi = randomPose(rng), pj = trial % 2 ? randomPose(rng) : pi;
    if (trial % 2 == 0) {
      const Eigen::Quaterniond dq(Eigen::AngleAxisd(0.01 * n(rng), Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized()));
      const Eigen::Quaterniond qj = Eigen::Quaterniond(pi[6], pi[3], pi[4], pi[5]) * dq;
      pj = {pi[0] + 0.01 * n(rng), pi[1], pi[2], qj.x(), qj.y(), qj.z(), qj.w()};
    }
    const ZeroMotionFactor zm(1e-4, 2e-4);
    worst_m = std::max(worst_m, vins_test::maxRelativeJacobianError(zm, {pi, pj}));
  }
  std::printf("largest relative Jacobian error: zero velocity %.2e, zero motion %.2e\n", worst_v, worst_m);
  EXPECT_LT(worst_v, 1e-6);
  EXPECT_LT(worst_m, 1e-6);
}

TEST(StandstillFactors, ResidualsAreZeroAtRestAndScaleWithTheSigmas) {
  Block sb = {0.01, -0.02, 0.0, 0, 0, 0, 0, 0, 0};
  const ZeroVelocityFactor zv(0.01);
  const double* p[] = {sb.data()};
  Eigen::Vector3d r;
  ASSERT_TRUE(zv.Evaluate(p, r.data(), nullptr));
  EXPECT_NEAR(r.x(), 1.0, 1e-12);
  EXPECT_NEAR(r.y(), -2.0, 1e-12);
  Block pose = {1, 2, 3, 0, 0, 0, 1};
  const ZeroMotionFactor zm(1e-3, 1e-3);
  const double* pp[] = {pose.data(), pose.data()};
  Eigen::Matrix<double, 6, 1> rm;
  ASSERT_TRUE(zm.Evaluate(pp, rm.data(), nullptr));
  EXPECT_LT(rm.norm(), 1e-12);
}

// Frame intervals of 20 Hz at 200 Hz IMU (11 samples, with the densities of the shared config) fed one after the
// other to a detector, the 40 features moving by `shift` px per interval.
class Feed {
 public:
  Feed(const StandstillOptions& o, StandstillDetector* d) : o_(o), d_(d), rng_(5) {
    for (int id = 0; id < 40; ++id) {
      vins_core::FeaturePoint fp;
      fp.id = id;
      fp.left_norm = Eigen::Vector3d(0.01 * id - 0.2, 0.005 * id, 1.0);
      frame_.features.push_back(fp);
    }
    d_->update(frame_, {}, NavState(), false);  // the first frame: nothing to compare with
  }
  std::vector<vins_core::ImuSample> imu(double gyro_rate, double acc_swing) {
    std::normal_distribution<double> n(0.0, 1.0);
    const double sa = o_.imu.acc_n * std::sqrt(o_.imu.rate_hz), sg = o_.imu.gyr_n * std::sqrt(o_.imu.rate_hz);
    std::vector<vins_core::ImuSample> out;
    for (int k = 0; k <= 10; ++k) {
      vins_core::ImuSample m;
      m.t_ns = k * 5000000;
      m.gyr = Eigen::Vector3d(gyro_rate, 0, 0) + sg * Eigen::Vector3d(n(rng_), n(rng_), n(rng_));
      m.acc = Eigen::Vector3d(9.81 + acc_swing * (k - 5) / 5.0, 0, 0) + sa * Eigen::Vector3d(n(rng_), n(rng_), n(rng_));
      out.push_back(m);
    }
    return out;
  }
  // One interval: true when the detector declares standstill at its end.
  bool step(double gyro_rate = 0.0, double acc_swing = 0.0, double shift_px = 0.0, double speed = 0.0) {
    for (auto& fp : frame_.features) fp.left_norm.x() += shift_px / o_.focal;
    NavState s;
    s.v = Eigen::Vector3d(speed, 0, 0);
    return d_->update(frame_, imu(gyro_rate, acc_swing), s, true);
  }

 private:
  StandstillOptions o_;
  StandstillDetector* d_;
  std::mt19937 rng_;
  vins_core::FeatureFrame frame_;
};

// The shipped thresholds, with the ZUPT switched on (try_zupt is off in the shipped config: docs/benchmarks.md).
StandstillOptions configOptions() {
  StandstillOptions o =
      standstillOptions(EstimatorConfig::load(std::string(VINS_SOURCE_DIR) + "/config/euroc/euroc_stereo_imu.yaml"));
  o.enabled = true;
  return o;
}

TEST(StandstillDetector, StillOnlyWhenImuQuietImageStillAndSlowForThreeIntervals) {
  const StandstillOptions o = configOptions();
  StandstillDetector d(o);
  Feed f(o, &d);
  int still = 0;
  for (int i = 0; i < 100; ++i) still += f.step(0.0, 0.0, 0.1);
  std::printf("still intervals: %d / 100 (the first %d wait for the run); IMU statistic of noise %.3f (1 = bound)\n",
              still, StandstillDetector::kMinQuietIntervals - 1, d.imuStatistic(f.imu(0.0, 0.0), Eigen::Vector3d::Zero()));
  EXPECT_EQ(still, 100 - (StandstillDetector::kMinQuietIntervals - 1));
  // Each of: rotating at 1 deg/s, a thrust change of 0.3 m/s^2 over the interval, 1 px of image motion, 0.2 m/s
  // ends the standstill, and it resumes only after 3 quiet intervals.
  const double rot = d.imuStatistic(f.imu(0.0175, 0.0), Eigen::Vector3d::Zero());
  const double thrust = d.imuStatistic(f.imu(0.0, 0.3), Eigen::Vector3d::Zero());
  std::printf("IMU statistic rotating at 1 deg/s: %.2f, thrust swing of 0.3 m/s^2: %.2f\n", rot, thrust);
  EXPECT_GT(rot, 1.0);
  EXPECT_GT(thrust, 1.0);
  const std::vector<std::vector<double>> moves = {{0.0175, 0, 0, 0}, {0, 0.3, 0, 0}, {0, 0, 1.0, 0}, {0, 0, 0, 0.2}};
  for (const auto& m : moves) {
    EXPECT_FALSE(f.step(m[0], m[1], m[2], m[3]));
    EXPECT_FALSE(f.step());
    EXPECT_FALSE(f.step());
    EXPECT_TRUE(f.step());
  }
  EXPECT_NEAR(d.lastDisparityPx(), 0.0, 1e-9);
  // A gyro bias is removed with the estimate's b_g.
  EXPECT_LE(d.imuStatistic(f.imu(0.0175, 0.0), Eigen::Vector3d(0.0175, 0, 0)), 1.0);
}

TEST(StandstillDetector, OffSwitchAndOnlyAtBeginning) {
  StandstillOptions o = configOptions();
  o.enabled = false;
  StandstillDetector off(o);
  Feed f_off(o, &off);
  for (int i = 0; i < 5; ++i) EXPECT_FALSE(f_off.step());
  o.enabled = true;
  o.only_at_beginning = true;
  StandstillDetector once(o);
  Feed f(o, &once);
  f.step();
  f.step();
  EXPECT_TRUE(f.step());
  EXPECT_FALSE(f.step(0.0, 0.0, 2.0));                 // moved
  for (int i = 0; i < 5; ++i) EXPECT_FALSE(f.step());  // still again, but latched
  once.clear();                                        // a reset re-arms it
  Feed again(o, &once);
  again.step();
  again.step();
  EXPECT_TRUE(again.step());
}

TEST(StandstillWindow, FlagsFollowTheWindow) {
  const StandstillOptions o = configOptions();
  StandstillWindow w(4, o);
  w.set(1, true, 0.05);
  w.set(2, true, 0.05);
  w.set(3, false, 0.05);
  w.dropSecondNewest(4);  // 2 and 3 merge: not still
  EXPECT_TRUE(w.still(1));
  EXPECT_FALSE(w.still(2));
  w.set(3, true, 0.05);
  w.dropOldest(4);
  EXPECT_TRUE(w.still(0));
  EXPECT_FALSE(w.still(1));
  EXPECT_TRUE(w.still(2));
  EXPECT_FALSE(w.still(3));
}

}  // namespace
}  // namespace vins_estimator
