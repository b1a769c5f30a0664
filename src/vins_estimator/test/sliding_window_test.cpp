// SlidingWindow (sliding_window.h): IMU prediction of the newest frame (eqs. 21-23 inverted), the two slides
// (the blocks keep their addresses, the states move), the IMU merge of a dropped frame, and the finite check.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

#include "vins_estimator/sliding_window.h"
#include "sim_helpers.h"

using vins_estimator::ImuPreintegration;
using vins_estimator::NavState;
using vins_estimator::SlidingWindow;

namespace {

// The simulator's IMU noise (sim_helpers.h).
vins_core::ImuNoise noise() { return vins_sim::imuNoise(vins_sim::SimOptions()); }

vins_core::StereoCalib calib() {
  vins_core::StereoCalib c;
  c.cam1.T_b_c(0, 3) = 0.11;
  return c;
}

// Free fall cancelled by the accelerometer: at rest the IMU measures +g; 0.05 s of that at 200 Hz.
std::unique_ptr<ImuPreintegration> atRest(double g) {
  const Eigen::Vector3d acc(0, 0, g), gyr = Eigen::Vector3d::Zero();
  auto p = std::make_unique<ImuPreintegration>(acc, gyr, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), noise());
  for (int k = 0; k < 10; ++k) p->push(0.005, acc, gyr);
  return p;
}

}  // namespace

TEST(SlidingWindow, PredictsTheNewestFrameFromThePreviousOne) {
  SlidingWindow w(3, calib());
  const Eigen::Vector3d g(0, 0, 9.81);
  w.setFrames(2);
  w.speedBias(0)[0] = 2.0;  // 2 m/s along x
  w.pre(1) = atRest(9.81);
  w.predict(1, g);
  const NavState s = w.state(1);
  EXPECT_NEAR(s.p.x(), 0.1, 1e-9);  // 2 m/s for 0.05 s, gravity cancelled
  EXPECT_NEAR(s.p.z(), 0.0, 1e-9);
  EXPECT_NEAR(s.v.x(), 2.0, 1e-9);
  EXPECT_NEAR(w.extrinsicMatrix(1)(0, 3), 0.11, 1e-12);
}

TEST(SlidingWindow, SlidesKeepBlockAddressesAndMergeTheDroppedImu) {
  SlidingWindow w(2, calib());
  double* pose0 = w.pose(0);
  w.setFrames(3);
  for (int k = 0; k < 3; ++k) {
    w.setStamp(k, 100 * k);
    w.pose(k)[0] = k;
    if (k > 0) w.pre(k) = atRest(9.81);
  }
  w.dropSecondNewest();  // frame 2 replaces frame 1, 0.1 s of IMU from frame 0
  EXPECT_EQ(w.frames(), 2);
  EXPECT_EQ(w.stamp(1), 200);
  EXPECT_EQ(w.pose(1)[0], 2.0);
  EXPECT_NEAR(w.pre(1)->sum_dt, 0.1, 1e-12);
  EXPECT_EQ(w.pre(2), nullptr);
  w.setFrames(3);
  w.setStamp(2, 300);
  w.pre(2) = atRest(9.81);
  w.dropOldest();
  EXPECT_EQ(w.pose(0), pose0);  // the same block, the next state in it
  EXPECT_EQ(w.pose(0)[0], 2.0);
  EXPECT_EQ(w.stamp(1), 300);
  EXPECT_EQ(w.pre(0), nullptr);
  EXPECT_TRUE(w.finite(1));
  w.speedBias(1)[4] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(w.finite(1));
  w.clear();
  EXPECT_EQ(w.frames(), 0);
  EXPECT_TRUE(w.finite(2));
}

TEST(SlidingWindow, RepropagatesOnlyIntervalsWhoseBiasMovedFar) {
  SlidingWindow w(2, calib());
  w.setFrames(3);
  w.pre(1) = atRest(9.81);
  w.pre(2) = atRest(9.81);
  w.speedBias(1)[3] = 0.2;  // b_a of frame 1 moved by 0.2 m/s^2 (> 0.1): interval 1 -> 2 is re-run
  EXPECT_EQ(w.repropagateIfBiasMoved(2), 1);
  EXPECT_NEAR(w.pre(2)->linearized_ba.x(), 0.2, 1e-12);
  EXPECT_EQ(w.repropagateIfBiasMoved(2), 0);
}

// Ceres orders the blocks of an elimination group by address, so the solve's summation order follows the blocks'
// addresses. They must be in window order, in one buffer, whatever the heap layout: before this, the offline
// trajectory of hover_then_fly changed with the length of the output path (8aeb59bc for 7 characters, 7895bbbc for
// 144), because pose_, sb_ and the extrinsics were three allocations in heap-dependent order.
TEST(SlidingWindow, ParameterBlocksLieInWindowOrderInOneBuffer) {
  SlidingWindow w(10, calib());
  const double* prev = nullptr;
  auto next = [&prev](const double* block, int prev_size) {
    if (prev) {
      EXPECT_EQ(block, prev + prev_size);
    }
    prev = block;
  };
  int prev_size = 0;
  for (int k = 0; k < w.capacity(); ++k) {
    next(w.pose(k), prev_size);
    next(w.speedBias(k), 7);
    prev_size = 9;
  }
  next(w.extrinsic(0), prev_size);
  next(w.extrinsic(1), 7);
  next(w.timeOffset(), 7);
  // The slides move states, not blocks.
  const double* pose3 = w.pose(3);
  w.setFrames(11);
  w.dropOldest();
  EXPECT_EQ(w.pose(3), pose3);
}
