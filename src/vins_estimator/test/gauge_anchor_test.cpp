// The gauge anchor after a solve (gauge_anchor.h): the oldest frame goes back to its pose before the solve (all of
// it, or its yaw and position), and the window moves rigidly: relative poses and body-frame velocities unchanged.
#include <gtest/gtest.h>

#include "vins_core/calibration.h"
#include "vins_estimator/gauge_anchor.h"
#include "vins_estimator/math_utils.h"

using vins_estimator::EstimatorConfig;
using vins_estimator::SlidingWindow;

namespace {

Eigen::Quaterniond ypr(double y, double p, double r) {
  return Eigen::Quaterniond(vins_estimator::rotationFromYawPitchRoll(Eigen::Vector3d(y, p, r)));
}

void set(SlidingWindow& w, int k, const Eigen::Vector3d& p, const Eigen::Quaterniond& q, const Eigen::Vector3d& v) {
  Eigen::Map<Eigen::Vector3d>(w.pose(k)) = p;
  Eigen::Map<Eigen::Quaterniond>(w.pose(k) + 3) = q;
  Eigen::Map<Eigen::Vector3d>(w.speedBias(k)) = v;
}

struct Frame {
  Eigen::Vector3d p, v;
  Eigen::Quaterniond q;
};
Frame get(SlidingWindow& w, int k) {
  return {Eigen::Map<Eigen::Vector3d>(w.pose(k)), Eigen::Map<Eigen::Vector3d>(w.speedBias(k)),
          Eigen::Quaterniond(Eigen::Map<Eigen::Quaterniond>(w.pose(k) + 3))};
}

// A window whose oldest frame the "solve" moved by a yaw of 0.1, a roll of 0.02 and 0.3 m.
SlidingWindow movedWindow(Eigen::Vector3d* p0_before, Eigen::Quaterniond* q0_before) {
  SlidingWindow w(3, vins_core::StereoCalib());
  *p0_before = Eigen::Vector3d(1, 2, 3);
  *q0_before = ypr(0.5, 0.1, -0.2);
  const Eigen::Quaterniond move = ypr(0.1, 0.0, 0.02);
  const Eigen::Vector3d shift(0.3, -0.1, 0.05);
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d p = *p0_before + Eigen::Vector3d(k, 0.5 * k, 0.1 * k);
    const Eigen::Quaterniond q = ypr(0.5 + 0.2 * k, 0.1, -0.2 + 0.1 * k);
    set(w, k, move * (p - *p0_before) + *p0_before + shift, move * q, move * Eigen::Vector3d(1.0, k, 0.5));
  }
  w.setFrames(3);
  return w;
}

void expectRigid(SlidingWindow& before, SlidingWindow& after) {
  const Frame a0 = get(before, 0), b0 = get(after, 0);
  for (int k = 1; k < 3; ++k) {
    const Frame a = get(before, k), b = get(after, k);
    EXPECT_LT((a0.q.inverse() * (a.p - a0.p) - b0.q.inverse() * (b.p - b0.p)).norm(), 1e-12);
    EXPECT_LT((a0.q.inverse() * a.q).angularDistance(b0.q.inverse() * b.q), 1e-12);
    EXPECT_LT((a.q.inverse() * a.v - b.q.inverse() * b.v).norm(), 1e-12);  // body-frame velocity
  }
}

// The moved window before (solved) and after (anchored) the anchor of `mode`.
struct Anchored {
  Eigen::Vector3d p0;
  Eigen::Quaterniond q0;
  SlidingWindow solved, anchored;
  explicit Anchored(EstimatorConfig::GaugeAnchor mode)
      : solved(movedWindow(&p0, &q0)), anchored(movedWindow(&p0, &q0)) {
    vins_estimator::anchorGauge(anchored, 2, p0, q0, mode);
  }
};

}  // namespace

TEST(GaugeAnchor, FullPoseRestoresTheOldestFrame) {
  Anchored t(EstimatorConfig::GaugeAnchor::kFullPose);
  const Frame f = get(t.anchored, 0);
  EXPECT_LT((f.p - t.p0).norm(), 1e-12);
  EXPECT_LT(f.q.angularDistance(t.q0), 1e-12);
  expectRigid(t.solved, t.anchored);
}

TEST(GaugeAnchor, YawPositionUndoesOnlyTheRotationAboutGravity) {
  Anchored t(EstimatorConfig::GaugeAnchor::kYawPosition);
  const Frame f = get(t.anchored, 0);
  EXPECT_LT((f.p - t.p0).norm(), 1e-12);
  // What is left between the attitude before the solve and the anchored one has no rotation about world z ...
  const Eigen::Matrix3d rest = t.q0.toRotationMatrix() * f.q.toRotationMatrix().transpose();
  EXPECT_NEAR(rest(1, 0) - rest(0, 1), 0.0, 1e-12);
  // ... but keeps the solved tilt change (the 0.02 rad roll of the move).
  EXPECT_GT(f.q.angularDistance(t.q0), 0.015);
  EXPECT_LT(f.q.angularDistance(t.q0), 0.025);
  expectRigid(t.solved, t.anchored);
}

TEST(GaugeAnchor, NoneLeavesTheWindowAlone) {
  Anchored t(EstimatorConfig::GaugeAnchor::kNone);
  for (int k = 0; k < 3; ++k) EXPECT_EQ((get(t.anchored, k).p - get(t.solved, k).p).norm(), 0.0);
}

// EuRoC's IMU has its x axis up (90 deg "pitch", where Euler yaw is undefined): a pure rotation about gravity is
// still undone exactly.
TEST(GaugeAnchor, YawPositionWorksWithTheXAxisUp) {
  const Eigen::Matrix3d before = ypr(0.3, M_PI / 2 - 1e-4, 0.1).toRotationMatrix();
  const Eigen::Matrix3d yaw = Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d dR =
      vins_estimator::gaugeRotation(before, yaw * before, EstimatorConfig::GaugeAnchor::kYawPosition);
  EXPECT_LT((dR * yaw * before - before).norm(), 1e-12);
}
