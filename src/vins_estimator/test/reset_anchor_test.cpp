// ResetAnchor (reset_anchor.h): the last good state dead-reckoned over the IMU, for at most kMaxSeconds, and the
// yaw + translation that places a re-initialized window's first pose on it (identity without a reset).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "vins_estimator/math_utils.h"
#include "vins_estimator/reset_anchor.h"

using vins_core::ImuSample;
using vins_estimator::NavState;
using vins_estimator::ResetAnchor;

namespace {
constexpr int64_t kMs = 1'000'000;

std::vector<ImuSample> atRest(int64_t t0, int64_t t1) {
  std::vector<ImuSample> out;
  for (int64_t t = t0; t <= t1; t += 5 * kMs) {
    ImuSample s;
    s.t_ns = t;
    s.acc = Eigen::Vector3d(0, 0, 9.81);
    out.push_back(s);
  }
  return out;
}
}  // namespace

TEST(ResetAnchor, WithoutAResetThePlacementIsTheIdentity) {
  ResetAnchor a(9.81);
  a.openWindow();
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  a.place(Eigen::Matrix3d::Identity(), Eigen::Vector3d(1, 2, 3), &R, &t);
  EXPECT_TRUE(R.isIdentity());
  EXPECT_TRUE(t.isZero());
}

TEST(ResetAnchor, PlacesTheNewFirstPoseOnTheDeadReckonedState) {
  ResetAnchor a(9.81);
  NavState last;
  last.t_ns = 1000 * kMs;
  last.p = Eigen::Vector3d(5, 0, 1);
  last.v = Eigen::Vector3d(1, 0, 0);
  last.q = Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()));
  a.start(last);
  a.feed(atRest(1005 * kMs, 1500 * kMs), 1500 * kMs);  // 0.5 s at 1 m/s along x
  a.openWindow();
  const Eigen::Matrix3d R_new(Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d p_new(0, 0, 0);
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  a.place(R_new, p_new, &R, &t);
  EXPECT_NEAR(vins_estimator::yawPitchRoll(R).x(), 0.7, 1e-9);  // yaw only: 0.5 - (-0.2)
  EXPECT_NEAR((R * p_new + t - Eigen::Vector3d(5.5, 0, 1)).norm(), 0.0, 1e-6);
  // Used up: the next window is not placed again.
  a.openWindow();
  a.place(R_new, p_new, &R, &t);
  EXPECT_TRUE(R.isIdentity());
}

// The EuRoC body frame (x up: pitch -1.2 rad) sits near the Euler singularity. A new initialization whose tilt is
// 6 deg off the anchor's must still get the anchor's heading: the Euler-yaw difference of the two poses would be
// 0.96 rad here instead of 0.70.
TEST(ResetAnchor, PlacementYawIsWellDefinedForABodyWithItsXAxisUp) {
  ResetAnchor a(9.81);
  const Eigen::Matrix3d body = vins_estimator::rotationFromYawPitchRoll(Eigen::Vector3d(0.0, -1.2, -3.02));
  NavState last;
  last.t_ns = 1000 * kMs;
  last.q = Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()).toRotationMatrix() * body);
  a.start(last);
  a.openWindow();
  const Eigen::Matrix3d R_new = Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                                Eigen::AngleAxisd(6.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                                body;
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  a.place(R_new, Eigen::Vector3d::Zero(), &R, &t);
  const Eigen::Vector3d ypr = vins_estimator::yawPitchRoll(R);
  EXPECT_NEAR(ypr.x(), 0.7, 0.005);  // measured 0.699
  EXPECT_NEAR(ypr.y(), 0.0, 1e-12);  // yaw only: gravity keeps the new window's tilt
  EXPECT_NEAR(ypr.z(), 0.0, 1e-12);
}

TEST(ResetAnchor, DeadReckonsForAtMostThreeSeconds) {
  ResetAnchor a(9.81);
  NavState last;
  last.t_ns = 0;
  last.v = Eigen::Vector3d(1, 0, 0);
  a.start(last);
  a.feed(atRest(5 * kMs, 5000 * kMs), 5000 * kMs);
  a.openWindow();
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  a.place(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), &R, &t);
  EXPECT_NEAR(t.x(), ResetAnchor::kMaxSeconds, 1e-6);  // stopped at 3 s of 1 m/s
}
