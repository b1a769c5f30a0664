// The newest state's marginal covariance (pose_covariance.h) on a tiny problem whose answer is known in closed
// form: priors on two poses, a speed-bias and a depth, a relative factor between the poses and one coupling the
// depth to the newest position. Checks the depth elimination, the gauge (oldest position and yaw conditioned on,
// its roll and pitch not), the world-frame rotation and the half-angle quaternion tangent of Ceres. Also the IMU
// covariance step (imu_covariance.h) against the closed form of a resting IMU.
#include <cmath>
#include <cstdio>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <gtest/gtest.h>

#include "vins_estimator/factors/pose_manifold.h"
#include "vins_estimator/imu_covariance.h"
#include "vins_estimator/pose_covariance.h"

namespace vins_estimator {
namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;

// World-frame rotation vector of q a^-1 (a: a fixed rotation), through Ceres' angle-axis.
template <typename T>
Eigen::Matrix<T, 3, 1> logLeft(const Eigen::Quaternion<T>& q, const Eigen::Quaterniond& a) {
  const Eigen::Quaternion<T> d = q * a.conjugate().cast<T>();
  const T wxyz[4] = {d.w(), d.x(), d.y(), d.z()};
  Eigen::Matrix<T, 3, 1> th;
  ceres::QuaternionToAngleAxis(wxyz, th.data());
  return th;
}

// r = [(p - p_bar) / sigma_p ; Log(q q_bar^-1) / sigma_r], per axis.
struct PosePrior {
  Eigen::Vector3d p_bar;
  Eigen::Quaterniond q_bar;
  Vec6 inv_sigma;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> p(x);
    const Eigen::Map<const Eigen::Quaternion<T>> q(x + 3);
    const Eigen::Matrix<T, 3, 1> th = logLeft(Eigen::Quaternion<T>(q), q_bar);
    for (int k = 0; k < 3; ++k) {
      r[k] = (p[k] - T(p_bar[k])) * T(inv_sigma[k]);
      r[3 + k] = th[k] * T(inv_sigma[3 + k]);
    }
    return true;
  }
};

// r = [(p1 - p0) - dp ; Log(q1 q0^-1)] / sigma: with q1 = q0 this is theta1 - theta0 to first order.
struct Relative {
  Eigen::Vector3d dp;
  double inv_sigma_p, inv_sigma_r;
  template <typename T>
  bool operator()(const T* x0, const T* x1, T* r) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q0(x0 + 3), q1(x1 + 3);
    const Eigen::Quaternion<T> d = q1 * q0.conjugate();
    const T wxyz[4] = {d.w(), d.x(), d.y(), d.z()};
    T th[3];
    ceres::QuaternionToAngleAxis(wxyz, th);
    for (int k = 0; k < 3; ++k) {
      r[k] = (x1[k] - x0[k] - T(dp[k])) * T(inv_sigma_p);
      r[3 + k] = th[k] * T(inv_sigma_r);
    }
    return true;
  }
};

struct VecPrior {  // r = (x - x_bar) / sigma, 9-dim
  Eigen::Matrix<double, 9, 1> x_bar, inv_sigma;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    for (int k = 0; k < 9; ++k) r[k] = (x[k] - T(x_bar[k])) * T(inv_sigma[k]);
    return true;
  }
};

struct DepthPrior {  // r = (d - 1) / sigma
  double inv_sigma;
  template <typename T>
  bool operator()(const T* d, T* r) const {
    r[0] = (d[0] - T(1.0)) * T(inv_sigma);
    return true;
  }
};

struct DepthCoupling {  // r = (d + p_x - c) / sigma
  double c, inv_sigma;
  template <typename T>
  bool operator()(const T* x, const T* d, T* r) const {
    r[0] = (d[0] + x[0] - T(c)) * T(inv_sigma);
    return true;
  }
};

TEST(PoseCovariance, MatchesTheClosedFormOfATinyWindow) {
  // Both poses tilted by 90 deg about x: the body z axis is horizontal, so a body-frame tangent or a yaw taken
  // about the body axis would condition on the wrong direction.
  const Eigen::Quaterniond q(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d p0(1, 2, 3), p1(1.5, 2.2, 3.1);
  double pose0[7] = {p0.x(), p0.y(), p0.z(), q.x(), q.y(), q.z(), q.w()};
  double pose1[7] = {p1.x(), p1.y(), p1.z(), q.x(), q.y(), q.z(), q.w()};
  double sb1[9] = {0.1, -0.2, 0.3, 0.01, 0.02, 0.03, 0.001, 0.002, 0.003};
  double depth = 1.0;
  const Vec6 sig0 = (Vec6() << 0.5, 0.5, 0.5, 0.02, 0.05, 0.3).finished();   // oldest: roll/pitch known
  const Vec6 sig1 = (Vec6() << 0.3, 0.4, 0.6, 0.1, 0.2, 0.15).finished();    // newest: anisotropic
  const double sig_rel_p = 0.05, sig_rel_r = 0.03, sig_d = 0.2, sig_c = 0.1;
  Eigen::Matrix<double, 9, 1> sig_sb, sb_bar;
  sig_sb << 0.2, 0.3, 0.4, 0.05, 0.06, 0.07, 0.004, 0.005, 0.006;
  for (int k = 0; k < 9; ++k) sb_bar[k] = sb1[k];

  ceres::Problem::Options popt;
  popt.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(popt);
  std::unique_ptr<ceres::Manifold> manifold(makePoseManifold());
  problem.AddParameterBlock(pose0, 7, manifold.get());
  problem.AddParameterBlock(pose1, 7, manifold.get());
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PosePrior, 6, 7>(
                               new PosePrior{p0, q, sig0.cwiseInverse()}),
                           nullptr, pose0);
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PosePrior, 6, 7>(
                               new PosePrior{p1, q, sig1.cwiseInverse()}),
                           nullptr, pose1);
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Relative, 6, 7, 7>(
                               new Relative{p1 - p0, 1 / sig_rel_p, 1 / sig_rel_r}),
                           nullptr, pose0, pose1);
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<VecPrior, 9, 9>(
                               new VecPrior{sb_bar, sig_sb.cwiseInverse()}),
                           nullptr, sb1);
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<DepthPrior, 1, 1>(new DepthPrior{1 / sig_d}), nullptr,
                           &depth);
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<DepthCoupling, 1, 7, 1>(
                               new DepthCoupling{p1.x() + 1.0, 1 / sig_c}),
                           nullptr, pose1, &depth);

  const StateCovariance c = newestStateCovariance(problem, pose0, pose1, sb1);
  ASSERT_TRUE(c.valid);
  // Closed form: information of each newest coordinate, the oldest one's position and yaw held fixed.
  const auto inf = [](double s) { return 1.0 / (s * s); };
  const double ld = inf(sig_d) + inf(sig_c);
  Eigen::Matrix<double, 15, 1> expect;
  expect[0] = 1.0 / (inf(sig1[0]) + inf(sig_rel_p) + inf(sig_c) - inf(sig_c) * inf(sig_c) / ld);  // depth Schur
  for (int k = 1; k < 3; ++k) expect[k] = 1.0 / (inf(sig1[k]) + inf(sig_rel_p));
  for (int k = 0; k < 2; ++k)  // world x, y: the oldest frame's roll/pitch prior in series with the relative one
    expect[3 + k] = 1.0 / (inf(sig1[3 + k]) + inf(sig_rel_r) * inf(sig0[3 + k]) / (inf(sig_rel_r) + inf(sig0[3 + k])));
  expect[5] = 1.0 / (inf(sig1[5]) + inf(sig_rel_r));  // world z: the oldest yaw is the gauge
  for (int k = 0; k < 9; ++k) expect[6 + k] = sig_sb[k] * sig_sb[k];
  double worst = 0.0, off = 0.0;
  for (int i = 0; i < 15; ++i) {
    worst = std::max(worst, std::abs(c.P(i, i) / expect[i] - 1.0));
    for (int j = 0; j < 15; ++j)
      if (i != j) off = std::max(off, std::abs(c.P(i, j)) / std::sqrt(expect[i] * expect[j]));
  }
  std::printf("diagonal: worst relative error %.2e; largest off-diagonal correlation %.2e\n", worst, off);
  std::printf("sigma p %.4f %.4f %.4f m, theta %.4f %.4f %.4f rad (expected %.4f %.4f %.4f / %.4f %.4f %.4f)\n",
              std::sqrt(c.P(0, 0)), std::sqrt(c.P(1, 1)), std::sqrt(c.P(2, 2)), std::sqrt(c.P(3, 3)),
              std::sqrt(c.P(4, 4)), std::sqrt(c.P(5, 5)), std::sqrt(expect[0]), std::sqrt(expect[1]),
              std::sqrt(expect[2]), std::sqrt(expect[3]), std::sqrt(expect[4]), std::sqrt(expect[5]));
  EXPECT_LT(worst, 1e-6);
  EXPECT_LT(off, 1e-6);

  // The gauge rotation turns p, theta and v, not the biases.
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const StateCovariance r = c.rotated(Rz);
  EXPECT_LT((r.P.block<3, 3>(0, 0) - Rz * c.P.block<3, 3>(0, 0) * Rz.transpose()).norm(), 1e-15);
  EXPECT_LT((r.P.block<6, 6>(9, 9) - c.P.block<6, 6>(9, 9)).norm(), 1e-15);
}

TEST(PoseCovariance, NoDepthOrSingularInformationIsInvalid) {
  double pose0[7] = {0, 0, 0, 0, 0, 0, 1}, pose1[7] = {1, 0, 0, 0, 0, 0, 1}, sb1[9] = {};
  ceres::Problem problem;
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Relative, 6, 7, 7>(
                               new Relative{Eigen::Vector3d(1, 0, 0), 1.0, 1.0}),
                           nullptr, pose0, pose1);
  problem.AddParameterBlock(sb1, 9);
  EXPECT_FALSE(newestStateCovariance(problem, pose0, pose1, sb1).valid);  // nothing to eliminate
  double depth = 1.0;
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<DepthPrior, 1, 1>(new DepthPrior{1.0}), nullptr, &depth);
  EXPECT_FALSE(newestStateCovariance(problem, pose0, pose1, sb1).valid);  // sb1 unconstrained: singular
}

TEST(ImuCovariance, RestingImuMatchesTheClosedForm) {
  // Level and at rest: the specific force is g along z, so z decouples from the tilt. Over T with white noise
  // only: var(theta) = sg^2 T, var(v_z) = sa^2 T, var(p_z) = sa^2 T^3 / 3.
  vins_core::ImuNoise n;
  n.acc_n = 2e-2;
  n.gyr_n = 1e-3;
  const double dt = 0.005, g = 9.81;
  const int steps = 400;
  StateCovariance c;
  c.valid = true;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  for (int k = 0; k < steps; ++k) propagateImuCovariance(&c, I, I, Eigen::Vector3d(0, 0, g), Eigen::Vector3d(0, 0, g), dt, n);
  const double T = steps * dt;
  const double e_th = c.P(5, 5) / (n.gyr_n * n.gyr_n * T) - 1.0;
  const double e_v = c.P(8, 8) / (n.acc_n * n.acc_n * T) - 1.0;
  const double e_p = c.P(2, 2) / (n.acc_n * n.acc_n * T * T * T / 3.0) - 1.0;
  // Tilt feeds horizontal velocity: var(v_x) = g^2 sg^2 T^3 / 3 + sa^2 T (theta_y -> v_x).
  const double e_vx = c.P(6, 6) / (g * g * n.gyr_n * n.gyr_n * T * T * T / 3.0 + n.acc_n * n.acc_n * T) - 1.0;
  std::printf("relative errors after %.1f s: theta %.2e, v_z %.2e, p_z %.2e, v_x %.2e\n", T, e_th, e_v, e_p, e_vx);
  EXPECT_LT(std::abs(e_th), 1e-9);
  EXPECT_LT(std::abs(e_v), 1e-9);
  EXPECT_LT(std::abs(e_p), 1e-4);  // discretization of the double integral
  EXPECT_LT(std::abs(e_vx), 1e-2);
}

}  // namespace
}  // namespace vins_estimator
