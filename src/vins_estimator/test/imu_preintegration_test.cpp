// IMU preintegration (eqs. 21-23) on noise-free synthetic IMU from an analytic trajectory: accuracy against
// the exact trajectory, bias Jacobians (second-order prediction), covariance properties and a Monte Carlo
// check, the IMU factor residual at the true states, merging, gap marking and bad input.
#include <cmath>
#include <cstdio>
#include <random>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "vins_estimator/factors/imu_factor.h"
#include "vins_estimator/imu_preintegration.h"
#include "vins_estimator/math_utils.h"
#include "lissajous_truth.h"

namespace vins_estimator {
namespace {

using vins_test::kGravity;
using vins_test::Truth;
using vins_test::truthAt;
// Specific force and body rate the IMU measures (noise-free, zero bias).
Eigen::Vector3d accAt(double t) { return vins_test::trueAccAt(t); }
Eigen::Vector3d gyrAt(double t) { return vins_test::trueGyrAt(t); }

vins_core::ImuNoise euroNoise() {
  vins_core::ImuNoise n;
  n.acc_n = 2.0e-3;
  n.gyr_n = 1.6968e-4;
  n.acc_w = 3.0e-3;
  n.gyr_w = 1.9393e-5;
  return n;
}

ImuPreintegration integrate(double t0, double T, double rate, const Eigen::Vector3d& ba = Eigen::Vector3d::Zero(),
                            const Eigen::Vector3d& bg = Eigen::Vector3d::Zero()) {
  const double dt = 1.0 / rate;
  const int n = static_cast<int>(std::lround(T * rate));
  ImuPreintegration pre(accAt(t0), gyrAt(t0), ba, bg, euroNoise());
  for (int k = 1; k <= n; ++k) pre.push(dt, accAt(t0 + k * dt), gyrAt(t0 + k * dt));
  return pre;
}

TEST(ImuPreintegration, BodyRatesOfTheTrajectoryAreConsistent) {
  // The test's own truth: omega_b equals the finite-difference rate of q (guards the reference itself).
  const double t = 0.7, h = 1e-5;
  const Eigen::Vector3d w_num = logQ(truthAt(t - h).q.inverse() * truthAt(t + h).q) / (2 * h);
  EXPECT_LT((w_num - gyrAt(t)).norm(), 1e-6);
}

TEST(ImuPreintegration, MatchesTheTrueTrajectoryOver100ms) {
  const double t0 = 1.0, T = 0.1;
  const ImuPreintegration pre = integrate(t0, T, 200.0);
  const Truth s0 = truthAt(t0), s1 = truthAt(t0 + T);
  const Eigen::Quaterniond qi = s0.q.inverse();
  const Eigen::Vector3d alpha = qi * (s1.p - s0.p - s0.v * T + 0.5 * kGravity * T * T);
  const Eigen::Vector3d beta = qi * (s1.v - s0.v + kGravity * T);
  const Eigen::Quaterniond gamma = qi * s1.q;
  const double e_p = (pre.delta_p - alpha).norm(), e_v = (pre.delta_v - beta).norm();
  const double e_q = logQ(gamma.inverse() * pre.delta_q).norm();
  std::printf("200 Hz, 0.1 s: |d alpha| = %.3e m, |d beta| = %.3e m/s, |d theta| = %.3e rad\n", e_p, e_v, e_q);
  EXPECT_NEAR(pre.sum_dt, T, 1e-12);
  EXPECT_LT(e_p, 1e-3);   // issue 5: 1 mm over 0.1 s
  EXPECT_LT(e_v, 5e-3);
  EXPECT_LT(e_q, 1e-4);
  EXPECT_FALSE(pre.has_gap);
  // Midpoint integration converges at second order: 4x the rate cuts the error well over 4x.
  const ImuPreintegration fine = integrate(t0, T, 800.0);
  EXPECT_LT((fine.delta_p - alpha).norm(), e_p / 8.0);
}

TEST(ImuPreintegration, ImuResidualVanishesAtTrueStates) {
  const double t0 = 2.0, T = 0.1;
  ImuPreintegration pre = integrate(t0, T, 200.0);
  const Truth a = truthAt(t0), b = truthAt(t0 + T);
  const Eigen::Vector3d z = Eigen::Vector3d::Zero();
  const Eigen::Matrix<double, 15, 1> r = pre.evaluate(a.p, a.q, a.v, z, z, b.p, b.q, b.v, z, z, kGravity);
  std::printf("unweighted residual at truth: alpha %.2e, beta %.2e, theta %.2e\n", r.segment<3>(0).norm(),
              r.segment<3>(3).norm(), r.segment<3>(6).norm());
  EXPECT_LT(r.segment<3>(kAlpha).norm(), 1e-3);
  EXPECT_LT(r.segment<3>(kBeta).norm(), 5e-3);
  EXPECT_LT(r.segment<3>(kTheta).norm(), 2e-4);
  EXPECT_EQ(r.tail<6>().norm(), 0.0);
  // Same through the factor (eq. 20 weighted): the whitened residual stays small against its noise; a
  // 5 cm position error on frame j is many sigmas.
  ImuFactor factor(&pre, kGravity);
  double pi[7] = {a.p.x(), a.p.y(), a.p.z(), a.q.x(), a.q.y(), a.q.z(), a.q.w()};
  double pj[7] = {b.p.x(), b.p.y(), b.p.z(), b.q.x(), b.q.y(), b.q.z(), b.q.w()};
  double si[9] = {a.v.x(), a.v.y(), a.v.z(), 0, 0, 0, 0, 0, 0};
  double sj[9] = {b.v.x(), b.v.y(), b.v.z(), 0, 0, 0, 0, 0, 0};
  const double* params[4] = {pi, si, pj, sj};
  Eigen::Matrix<double, 15, 1> rw;
  ASSERT_TRUE(factor.Evaluate(params, rw.data(), nullptr));
  pj[0] += 0.05;
  Eigen::Matrix<double, 15, 1> rw_off;
  ASSERT_TRUE(factor.Evaluate(params, rw_off.data(), nullptr));
  EXPECT_GT(rw_off.norm(), 100.0 * rw.norm());
}

TEST(ImuPreintegration, BiasJacobiansPredictReintegrationToSecondOrder) {
  const double t0 = 0.5, T = 0.1;
  const ImuPreintegration base = integrate(t0, T, 200.0);
  const Eigen::Vector3d dir_a(0.3, -0.2, 0.5), dir_g(0.02, 0.03, -0.025);
  double prev[3] = {0, 0, 0};
  for (double eps : {1.0, 0.5, 0.25}) {
    const Eigen::Vector3d ba = eps * dir_a, bg = eps * dir_g;
    ImuPreintegration re = base;
    re.repropagate(ba, bg);
    const double e_p = (base.correctedDeltaP(ba, bg) - re.delta_p).norm();
    const double e_v = (base.correctedDeltaV(ba, bg) - re.delta_v).norm();
    const double e_q = logQ(base.correctedDeltaQ(bg).inverse() * re.delta_q).norm();
    const double e0_v = (base.delta_v - re.delta_v).norm();
    std::printf("eps %.2f: first-order error p %.3e v %.3e q %.3e (uncorrected v %.3e)\n", eps, e_p, e_v, e_q, e0_v);
    EXPECT_LT(e_v, 0.02 * e0_v);
    if (prev[0] > 0) {  // error shrinks ~4x when the perturbation halves
      EXPECT_GT(prev[0] / e_p, 3.0);
      EXPECT_LT(prev[0] / e_p, 5.0);
      EXPECT_GT(prev[1] / e_v, 3.0);
      EXPECT_LT(prev[1] / e_v, 5.0);
      EXPECT_GT(prev[2] / e_q, 3.0);
      EXPECT_LT(prev[2] / e_q, 5.0);
    }
    prev[0] = e_p;
    prev[1] = e_v;
    prev[2] = e_q;
  }
}

TEST(ImuPreintegration, CovarianceIsSymmetricPositiveDefiniteAndGrows) {
  ImuPreintegration pre(accAt(0.0), gyrAt(0.0), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), euroNoise());
  Eigen::Matrix<double, 15, 1> prev_diag = Eigen::Matrix<double, 15, 1>::Zero();
  for (int k = 1; k <= 40; ++k) {
    pre.push(0.005, accAt(k * 0.005), gyrAt(k * 0.005));
    const auto& C = pre.covariance;
    EXPECT_EQ((C - C.transpose()).norm(), 0.0);
    const double min_ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 15, 15>>(C).eigenvalues().minCoeff();
    // One midpoint step ties alpha to beta (both driven by the same two noises); from the second on, PD.
    if (k >= 2) EXPECT_GT(min_ev, 0.0) << "step " << k;
    for (int i = 0; i < 15; ++i) EXPECT_GT(C(i, i), prev_diag(i)) << "entry " << i << " step " << k;
    prev_diag = C.diagonal();
  }
  // The weight of eq. 20: U^T U = C^-1.
  const Eigen::Matrix<double, 15, 15> U = pre.sqrtInformation();
  EXPECT_LT((U.transpose() * U * pre.covariance - Eigen::Matrix<double, 15, 15>::Identity()).norm(), 1e-6);
  EXPECT_EQ(U(14, 0), 0.0);  // upper triangular
}

TEST(ImuPreintegration, CovarianceMatchesMonteCarlo) {
  // Sample-level noise (density / sqrt(dt) per sample, bias random walk per step), inflated so it dominates.
  vins_core::ImuNoise noise;
  noise.acc_n = 0.05;
  noise.gyr_n = 0.01;
  noise.acc_w = 0.02;
  noise.gyr_w = 0.002;
  const double dt = 0.005, t0 = 1.0;
  const int steps = 20, trials = 2000;
  std::mt19937 rng(42);
  std::normal_distribution<double> n01(0.0, 1.0);
  auto randn3 = [&] { return Eigen::Vector3d(n01(rng), n01(rng), n01(rng)); };
  ImuPreintegration nominal(accAt(t0), gyrAt(t0), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), noise);
  for (int k = 1; k <= steps; ++k) nominal.push(dt, accAt(t0 + k * dt), gyrAt(t0 + k * dt));
  Eigen::Matrix<double, 15, 15> sample_cov = Eigen::Matrix<double, 15, 15>::Zero();
  for (int trial = 0; trial < trials; ++trial) {
    Eigen::Vector3d ba = Eigen::Vector3d::Zero(), bg = Eigen::Vector3d::Zero();
    const double sa = noise.acc_n / std::sqrt(dt), sg = noise.gyr_n / std::sqrt(dt);
    ImuPreintegration pre(accAt(t0) + sa * randn3(), gyrAt(t0) + sg * randn3(), Eigen::Vector3d::Zero(),
                          Eigen::Vector3d::Zero(), noise);
    for (int k = 1; k <= steps; ++k) {
      ba += noise.acc_w * std::sqrt(dt) * randn3();
      bg += noise.gyr_w * std::sqrt(dt) * randn3();
      pre.push(dt, accAt(t0 + k * dt) + ba + sa * randn3(), gyrAt(t0 + k * dt) + bg + sg * randn3());
    }
    Eigen::Matrix<double, 15, 1> e;
    e << pre.delta_p - nominal.delta_p, pre.delta_v - nominal.delta_v, logQ(nominal.delta_q.inverse() * pre.delta_q),
        ba, bg;
    sample_cov += e * e.transpose() / trials;
  }
  for (int i = 0; i < 15; ++i) {
    const double ratio = sample_cov(i, i) / nominal.covariance(i, i);
    EXPECT_GT(ratio, 0.85) << "entry " << i;
    EXPECT_LT(ratio, 1.15) << "entry " << i;
  }
  std::printf("Monte Carlo / propagated variance: alpha_x %.3f beta_x %.3f theta_x %.3f b_a %.3f b_g %.3f\n",
              sample_cov(0, 0) / nominal.covariance(0, 0), sample_cov(3, 3) / nominal.covariance(3, 3),
              sample_cov(6, 6) / nominal.covariance(6, 6), sample_cov(9, 9) / nominal.covariance(9, 9),
              sample_cov(12, 12) / nominal.covariance(12, 12));
}

TEST(ImuPreintegration, AppendEqualsOneIntegration) {
  const double t0 = 3.0, dt = 0.005;
  ImuPreintegration whole = integrate(t0, 0.1, 200.0);
  ImuPreintegration first = integrate(t0, 0.05, 200.0);
  ImuPreintegration second(accAt(t0 + 0.05), gyrAt(t0 + 0.05), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                           euroNoise());
  for (int k = 11; k <= 20; ++k) second.push(dt, accAt(t0 + k * dt), gyrAt(t0 + k * dt));
  first.append(second);
  EXPECT_NEAR(first.sum_dt, whole.sum_dt, 1e-12);
  EXPECT_LT((first.delta_p - whole.delta_p).norm(), 1e-12);
  EXPECT_LT((first.delta_v - whole.delta_v).norm(), 1e-12);
  EXPECT_LT((first.covariance - whole.covariance).norm(), 1e-15);
  EXPECT_LT((first.jacobian - whole.jacobian).norm(), 1e-12);
}

TEST(ImuPreintegration, RepropagateWithSameBiasIsIdentity) {
  ImuPreintegration pre = integrate(0.0, 0.1, 200.0, Eigen::Vector3d(0.1, 0, 0), Eigen::Vector3d(0, 0.01, 0));
  ImuPreintegration re = pre;
  re.repropagate(pre.linearized_ba, pre.linearized_bg);
  EXPECT_LT((re.delta_p - pre.delta_p).norm(), 1e-15);
  EXPECT_LT((re.covariance - pre.covariance).norm(), 1e-18);
}

TEST(ImuPreintegration, GapOver50msIsMarkedAndBadInputThrows) {
  ImuPreintegration pre(accAt(0.0), gyrAt(0.0), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), euroNoise());
  pre.push(0.005, accAt(0.005), gyrAt(0.005));
  pre.push(0.045, accAt(0.05), gyrAt(0.05));
  EXPECT_FALSE(pre.has_gap);
  pre.push(0.06, accAt(0.11), gyrAt(0.11));
  EXPECT_TRUE(pre.has_gap);
  const size_t n = pre.dt_buf.size();
  EXPECT_THROW(pre.push(0.0, accAt(0.12), gyrAt(0.12)), std::invalid_argument);
  EXPECT_THROW(pre.push(0.005, Eigen::Vector3d(NAN, 0, 0), gyrAt(0.12)), std::invalid_argument);
  EXPECT_THROW(pre.push(0.005, accAt(0.12), Eigen::Vector3d(0, INFINITY, 0)), std::invalid_argument);
  EXPECT_EQ(pre.dt_buf.size(), n);  // rejected samples leave the state untouched
  EXPECT_TRUE(pre.delta_p.allFinite());
}

}  // namespace
}  // namespace vins_estimator
