// Stereo-inertial initialization (paper 2.3) on synthetic windows, static and moving, with IMU noise and
// biases and 0.5 px pixel noise: gravity direction < 0.5 deg, velocity < 0.05 m/s, gyro bias < 0.002 rad/s.
#include <gtest/gtest.h>

#include <cstdlib>
#include <memory>
#include <sstream>

#include "lissajous_truth.h"
#include "sim_helpers.h"
#include "vins_estimator/initializer.h"
#include "vins_estimator/math_utils.h"

using namespace vins_estimator;

namespace {

struct WindowResult {
  double gravity_deg = 0, max_vel_err = 0, max_pos_err = 0, bg_err = 0, roll_pitch_deg = 0;
  InitAttempt attempt;
  bool ok = false;
};

WindowResult runWindow(bool moving, int first, int stride, bool noisy = true) {
  vins_sim::SimOptions so;
  so.duration_s = 6.0;
  if (!noisy) {
    so.imu_noise = false;
    so.pixel_noise = 0.0;
  }
  vins_sim::Trajectory traj;
  traj.moving = moving;
  const auto d = vins_sim::simulate(traj, so);
  const auto calib = vins_sim::simCalib();
  const vins_core::ImuNoise noise = vins_sim::imuNoise(so);

  FeatureManagerOptions fo;
  FeatureManager fm(fo);
  InitializerOptions io;
  Initializer init(io);
  const int frames = 11;
  std::vector<int> idx;
  for (int k = 0; k < frames; ++k) idx.push_back(first + k * stride);
  // Frames of the window; the skipped frames' IMU is merged into the intervals (as the window does).
  std::vector<std::unique_ptr<ImuPreintegration>> pre(frames);
  std::vector<ImuPreintegration*> raw(frames, nullptr);
  for (int k = 0; k < frames; ++k) {
    fm.addFrame(k, d.frames[idx[k]]);
    if (k == 0) continue;
    const int64_t t0 = d.frames[idx[k - 1]].stamp_ns, t1 = d.frames[idx[k]].stamp_ns;
    const auto samples = vins_sim::imuBetween(d.imu, t0 - 1, t1);  // starts with the sample at t0
    pre[k] = std::make_unique<ImuPreintegration>(samples.front().acc, samples.front().gyr, Eigen::Vector3d::Zero(),
                                                 Eigen::Vector3d::Zero(), noise);
    for (size_t s = 1; s < samples.size(); ++s)
      pre[k]->push((samples[s].t_ns - samples[s - 1].t_ns) * 1e-9, samples[s].acc, samples[s].gyr);
    raw[k] = pre[k].get();
  }
  Eigen::Matrix3d R_b_c[2] = {calib.cam0.R_b_c(), calib.cam1.R_b_c()};
  Eigen::Vector3d p_b_c[2] = {calib.cam0.p_b_c(), calib.cam1.p_b_c()};
  InitSolution sol;
  WindowResult r;
  r.ok = init.initialize(fm, frames - 1, raw, R_b_c, p_b_c, &sol, &r.attempt);
  if (!r.ok) return r;
  // Truth in C0: gravity W g = [0 0 g] seen from the first left camera.
  const Eigen::Matrix3d R_w_c0 = d.truth[idx[0]].R * calib.cam0.R_b_c();
  const Eigen::Vector3d g_c0 = R_w_c0.transpose() * Eigen::Vector3d(0, 0, so.g);
  r.gravity_deg = std::acos(std::min(1.0, sol.g_c0.normalized().dot(g_c0.normalized()))) * 180 / M_PI;
  for (int k = 0; k < frames; ++k) {
    const auto& t = d.truth[idx[k]];
    const Eigen::Vector3d v_b = t.R.transpose() * t.v;
    r.max_vel_err = std::max(r.max_vel_err, (sol.v_b[k] - v_b).norm());
    // World frame: roll and pitch of every body frame must match the truth (z opposite to gravity).
    const Eigen::Vector3d ypr_est = yawPitchRoll(sol.R_w_b[k]), ypr_gt = yawPitchRoll(t.R);
    r.roll_pitch_deg =
        std::max(r.roll_pitch_deg, (ypr_est.tail<2>() - ypr_gt.tail<2>()).cwiseAbs().maxCoeff() * 180 / M_PI);
  }
  EXPECT_NEAR(yawPitchRoll(sol.R_w_b[0]).x(), 0.0, 1e-9);  // zero yaw
  EXPECT_LT(sol.p_w_b[0].norm(), 1e-9);                      // first body at the origin
  {
    // PnP body positions relative to frame 0, against the truth (in C0).
    double max_dp = 0;
    for (int k = 0; k < frames; ++k) {
      const Eigen::Vector3d gt = R_w_c0.transpose() * (d.truth[idx[k]].p - d.truth[idx[0]].p);
      max_dp = std::max(max_dp, (sol.p_c0_b[k] - sol.p_c0_b[0] - gt).norm());
    }
    r.max_pos_err = max_dp;
  }
  r.bg_err = (sol.b_g - d.bias_g[idx[frames / 2]]).norm();
  std::printf("%s: gravity %.3f deg, velocity %.4f m/s, gyro bias %.5f rad/s, roll/pitch %.3f deg, inliers %d, "
              "residual %.4g, PnP position %.4f m\n",
              moving ? "moving" : "static", r.gravity_deg, r.max_vel_err, r.bg_err, r.roll_pitch_deg,
              r.attempt.pnp_inliers, r.attempt.residual, r.max_pos_err);
  return r;
}

}  // namespace

TEST(Initializer, StaticStartWithoutExcitation) {
  const WindowResult r = runWindow(false, 0, 2);
  ASSERT_TRUE(r.ok) << r.attempt.reason;
  EXPECT_EQ(r.attempt.result, InitResult::kSuccess);
  EXPECT_LT(r.gravity_deg, 0.5);
  EXPECT_LT(r.max_vel_err, 0.05);
  EXPECT_LT(r.bg_err, 0.002);
  EXPECT_LT(r.roll_pitch_deg, 0.5);
  EXPECT_LT(r.attempt.gravity_error, 0.5);
}

TEST(Initializer, WhileMoving) {
  const WindowResult r = runWindow(true, 40, 4);
  ASSERT_TRUE(r.ok) << r.attempt.reason;
  EXPECT_LT(r.gravity_deg, 0.5);
  EXPECT_LT(r.max_vel_err, 0.05);
  EXPECT_LT(r.bg_err, 0.002);
  EXPECT_LT(r.roll_pitch_deg, 0.5);
}

// Noise-free data pins the formulation (eqs. 28-36) itself; only the unestimated accelerometer bias remains.
TEST(Initializer, NoiseFreeWindowsAreNearlyExact) {
  for (bool moving : {false, true}) {
    const WindowResult r = runWindow(moving, moving ? 40 : 0, moving ? 4 : 2, false);
    ASSERT_TRUE(r.ok) << r.attempt.reason;
    EXPECT_LT(r.bg_err, 2e-4);
    EXPECT_LT(r.max_vel_err, 0.01);
  }
}

TEST(Initializer, FailsWithReasonWhenFeaturesAreMissing) {
  vins_sim::SimOptions so;
  so.duration_s = 1.0;
  so.max_features = 20;  // below init_min_features = 30
  const auto d = vins_sim::simulate(vins_sim::Trajectory(), so);
  FeatureManager fm{FeatureManagerOptions()};
  for (int k = 0; k < 11; ++k) fm.addFrame(k, d.frames[k]);
  std::vector<ImuPreintegration*> pre(11, nullptr);
  Eigen::Matrix3d R[2] = {Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity()};
  Eigen::Vector3d p[2] = {Eigen::Vector3d::Zero(), Eigen::Vector3d(0.11, 0, 0)};
  InitSolution sol;
  InitAttempt a;
  EXPECT_FALSE(Initializer(InitializerOptions()).initialize(fm, 10, pre, R, p, &sol, &a));
  EXPECT_EQ(a.result, InitResult::kFailed);
  EXPECT_NE(a.reason.find("too few features"), std::string::npos) << a.reason;
  EXPECT_EQ(a.num_features, 20);
  const std::string json = toJson(a);
  EXPECT_NE(json.find("\"result\": \"failed\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"num_features\": 20"), std::string::npos) << json;
}

// Initializer::solveGyroBiasTd on the analytic Lissajous flight (rates 1-2 rad/s): a gyro biased by b_g and camera
// rotations taken dtd after the frames' IMU stamps. The joint solve finds both; the bias-only solve of VINS-Mono
// takes the offset's rotations into the bias.
namespace {

struct TdWindow {
  std::vector<std::unique_ptr<ImuPreintegration>> owned;
  std::vector<ImuPreintegration*> pre;
  std::vector<Eigen::Matrix3d> R_c0_b;
};

TdWindow tdWindow(double t0, double dtd, const Eigen::Vector3d& b_g, bool still) {
  auto gyr = [&](double t) -> Eigen::Vector3d { return (still ? Eigen::Vector3d::Zero() : vins_test::trueGyrAt(t)) + b_g; };
  auto acc = [&](double t) -> Eigen::Vector3d { return still ? Eigen::Vector3d(0, 0, 9.81) : vins_test::trueAccAt(t); };
  auto rot = [&](double t) -> Eigen::Matrix3d {
    return still ? Eigen::Matrix3d::Identity() : vins_test::truthAt(t).q.toRotationMatrix();
  };
  vins_core::ImuNoise noise;
  noise.acc_n = 0.08;
  noise.gyr_n = 0.004;
  noise.acc_w = 2e-4;
  noise.gyr_w = 2e-5;
  TdWindow w;
  const int frames = 11, per_frame = 10;  // 20 Hz frames, 200 Hz IMU
  const double dt = 0.005;
  w.pre.assign(frames, nullptr);
  const Eigen::Matrix3d R0 = rot(t0 + dtd);
  for (int k = 0; k < frames; ++k) {
    const double tk = t0 + k * per_frame * dt;
    w.R_c0_b.push_back(R0.transpose() * rot(tk + dtd));  // the camera's rotation, dtd after the frame's stamp
    if (k == 0) continue;
    const double ts = tk - per_frame * dt;
    w.owned.push_back(std::make_unique<ImuPreintegration>(acc(ts), gyr(ts), Eigen::Vector3d::Zero(),
                                                          Eigen::Vector3d::Zero(), noise));
    for (int s = 1; s <= per_frame; ++s) w.owned.back()->push(dt, acc(ts + s * dt), gyr(ts + s * dt));
    w.pre[k] = w.owned.back().get();
  }
  return w;
}

}  // namespace

TEST(InitializerTd, JointSolveRecoversTheOffsetAndTheBias) {
  const Eigen::Vector3d b_g(0.01, -0.015, 0.008);
  for (double dtd : {-0.010, 0.005, 0.015}) {
    TdWindow w = tdWindow(1.0, dtd, b_g, false);
    const Initializer::GyroBiasTd x = Initializer::solveGyroBiasTd(w.R_c0_b, w.pre, 1e-3);
    const Eigen::Vector3d bias_only = Initializer::solveGyroBias(w.R_c0_b, w.pre);
    std::printf("[ measured ] dtd %+.1f ms: joint %+.2f ms (sigma %.3f), bias error %.5f rad/s (bias-only solve "
                "%.5f); without the prior %+.3f ms\n", dtd * 1e3, x.dtd * 1e3, x.dtd_sigma * 1e3,
                (x.dbg - b_g).norm(), (bias_only - b_g).norm(),
                Initializer::solveGyroBiasTd(w.R_c0_b, w.pre, 0.0).dtd * 1e3);
    // Without the prior the first-order model is exact to 1 %; the prior (the default's) keeps a share of dtd at 0
    // on this gentle flight (angular accelerations of 1-2 rad/s^2, against tens in a fast one).
    EXPECT_NEAR(Initializer::solveGyroBiasTd(w.R_c0_b, w.pre, 0.0).dtd, dtd, 0.01 * std::abs(dtd));
    EXPECT_NEAR(x.dtd, dtd, 0.2 * std::abs(dtd));
    EXPECT_LT(x.dtd_sigma, 0.1 * std::abs(dtd));  // noise-free: only the model's error is left in the residuals
    EXPECT_LT((x.dbg - b_g).norm(), 0.3 * (bias_only - b_g).norm());
  }
  // Without an offset the joint solve adds nothing: the bias as the bias-only solve finds it, dtd ~ 0.
  TdWindow w = tdWindow(1.0, 0.0, b_g, false);
  const Initializer::GyroBiasTd x = Initializer::solveGyroBiasTd(w.R_c0_b, w.pre, 1e-3);
  EXPECT_LT(std::abs(x.dtd), 1e-4);
  EXPECT_LT((x.dbg - Initializer::solveGyroBias(w.R_c0_b, w.pre)).norm(), 1e-4);
}

TEST(InitializerTd, StillStartLeavesTdAlone) {
  // A still body: the rotation rate does not change, td is not observable, and the prior keeps dtd at 0.
  const Eigen::Vector3d b_g(0.01, -0.015, 0.008);
  TdWindow w = tdWindow(1.0, 0.010, b_g, true);
  const Initializer::GyroBiasTd x = Initializer::solveGyroBiasTd(w.R_c0_b, w.pre, 1e-3);
  EXPECT_LT(std::abs(x.dtd), 1e-4);
  EXPECT_LT((x.dbg - b_g).norm(), 1e-4);
}
