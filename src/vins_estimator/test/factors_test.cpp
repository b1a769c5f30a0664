// Analytic Jacobians of every factor against central differences in the tangent space (issue 5: relative
// error below 1e-6 at random states), ceres::GradientChecker, and the residuals' geometry (eqs. 20, 24-27).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <tuple>
#include <vector>

#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include "vins_estimator/factor_pool.h"
#include "vins_estimator/factors/bias_prior_factor.h"
#include "vins_estimator/factors/extrinsic_prior_factor.h"
#include "vins_estimator/factors/imu_factor.h"
#include "vins_estimator/factors/pose_manifold.h"
#include "vins_estimator/factors/reprojection_factor.h"
#include "vins_estimator/factors/right_tangent_cost.h"
#include "vins_estimator/factors/time_offset_factor.h"
#include "vins_estimator/math_utils.h"
#include "vins_estimator/time_offset.h"
#include "jacobian_check.h"
#include "sim_helpers.h"

namespace vins_estimator {
namespace {

using Block = std::vector<double>;
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using vins_test::maxRelativeJacobianError;

Block randomPose(std::mt19937& rng, double p_scale = 1.0) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  q.normalize();
  return {p_scale * n(rng), p_scale * n(rng), p_scale * n(rng), q.x(), q.y(), q.z(), q.w()};
}

Block pose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  return {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
}

// Ceres' own checker (tangent-space comparison through the manifolds).
void expectGradientCheckerPasses(const ceres::CostFunction* cost, std::vector<Block> blocks) {
  const PoseManifold manifold;
  std::vector<const ceres::Manifold*> manifolds;
  std::vector<double*> ptrs;
  for (auto& b : blocks) {
    manifolds.push_back(b.size() == 7 ? &manifold : nullptr);
    ptrs.push_back(b.data());
  }
  ceres::NumericDiffOptions opts;
  ceres::GradientChecker checker(cost, &manifolds, opts);
  // No ProbeResults: its Eigen matrices are allocated by libceres (SSE alignment) and would be freed here, where
  // -march=native gives Eigen AVX's (vins_build.cmake). The central-difference checks beside it report the entries.
  EXPECT_TRUE(checker.Probe(ptrs.data(), 1e-5, nullptr)) << "ceres::GradientChecker rejects the Jacobians";
}

ImuPreintegration randomPreintegration(std::mt19937& rng, const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) {
  std::normal_distribution<double> n(0.0, 1.0);
  vins_core::ImuNoise noise;
  noise.acc_n = 0.08;
  noise.gyr_n = 0.004;
  noise.acc_w = 0.00004;
  noise.gyr_w = 2.0e-6;
  auto acc = [&] { return Eigen::Vector3d(n(rng), n(rng), 9.81 + n(rng)); };
  auto gyr = [&] { return Eigen::Vector3d(0.5 * n(rng), 0.5 * n(rng), 0.5 * n(rng)); };
  ImuPreintegration pre(acc(), gyr(), ba, bg, noise);
  for (int k = 0; k < 20; ++k) pre.push(0.005, acc(), gyr());
  return pre;
}

TEST(ImuFactor, JacobiansMatchCentralDifferences) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector3d g(0, 0, 9.81);
  double worst = 0.0;
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Vector3d ba0(0.1 * n(rng), 0.1 * n(rng), 0.1 * n(rng)), bg0(0.01 * n(rng), 0.01 * n(rng), 0.01 * n(rng));
    ImuPreintegration pre = randomPreintegration(rng, ba0, bg0);
    ImuFactor factor(&pre, g);
    // Biases away from the linearization point exercise the bias-correction Jacobians.
    Block sb_i(9), sb_j(9);
    for (int k = 0; k < 9; ++k) {
      sb_i[k] = (k < 3 ? 1.0 : k < 6 ? 0.2 : 0.05) * n(rng);
      sb_j[k] = (k < 3 ? 1.0 : k < 6 ? 0.2 : 0.05) * n(rng);
    }
    std::vector<Block> blocks = {randomPose(rng), sb_i, randomPose(rng), sb_j};
    worst = std::max(worst, maxRelativeJacobianError(factor, blocks));
    if (trial < 3) expectGradientCheckerPasses(&factor, blocks);
  }
  std::printf("ImuFactor: worst relative Jacobian error %.2e\n", worst);
}

TEST(ImuFactor, NullJacobianPointersAreSkipped) {
  std::mt19937 rng(8);
  ImuPreintegration pre = randomPreintegration(rng, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  ImuFactor factor(&pre, Eigen::Vector3d(0, 0, 9.81));
  std::vector<Block> blocks = {randomPose(rng), Block(9, 0.1), randomPose(rng), Block(9, 0.2)};
  double* ptrs[4] = {blocks[0].data(), blocks[1].data(), blocks[2].data(), blocks[3].data()};
  RowMat J_all(15, 9), J_one(15, 9);
  double r_all[15], r_one[15];
  double* jac_all[4] = {nullptr, J_all.data(), nullptr, nullptr};
  EXPECT_TRUE(factor.Evaluate(ptrs, r_all, jac_all));
  std::vector<RowMat> full = {RowMat(15, 7), RowMat(15, 9), RowMat(15, 7), RowMat(15, 9)};
  double* jac_full[4] = {full[0].data(), full[1].data(), full[2].data(), full[3].data()};
  EXPECT_TRUE(factor.Evaluate(ptrs, r_one, jac_full));
  EXPECT_LT((J_all - full[1]).norm(), 1e-12);
  for (int k = 0; k < 15; ++k) EXPECT_DOUBLE_EQ(r_all[k], r_one[k]);
}

// A landmark seen from two random frames: exact projections make every visual residual vanish.
struct StereoScene {
  Block pose_i, pose_j, ext0, ext1;
  Eigen::Vector3d obs_i_left, obs_j_left, obs_j_right, obs_i_right;
  double inv_depth;
};

Eigen::Vector3d projectTo(const Eigen::Vector3d& pw, const Block& body, const Block& ext) {
  const Eigen::Vector3d p_wb(body[0], body[1], body[2]), p_bc(ext[0], ext[1], ext[2]);
  const Eigen::Quaterniond q_wb(body[6], body[3], body[4], body[5]), q_bc(ext[6], ext[3], ext[4], ext[5]);
  const Eigen::Vector3d pc = q_bc.inverse() * (q_wb.inverse() * (pw - p_wb) - p_bc);
  return pc / pc.z();
}

StereoScene randomScene(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  StereoScene s;
  // Cameras looking along +z of the body; EuRoC-like 11 cm baseline with a small relative rotation.
  const Eigen::Quaterniond q_bc0 = expQ(Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.3);
  s.ext0 = pose(Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.1, q_bc0);
  s.ext1 = pose(Eigen::Vector3d(s.ext0[0] + 0.11, s.ext0[1], s.ext0[2]),
                q_bc0 * expQ(Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.05));
  s.pose_i = pose(Eigen::Vector3d(u(rng), u(rng), u(rng)), expQ(Eigen::Vector3d(u(rng), u(rng), u(rng))));
  s.pose_j = pose(Eigen::Vector3d(s.pose_i[0] + u(rng), s.pose_i[1] + u(rng), s.pose_i[2] + u(rng)),
                  Eigen::Quaterniond(s.pose_i[6], s.pose_i[3], s.pose_i[4], s.pose_i[5]) *
                      expQ(Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.3));
  // Landmark 3-8 m in front of camera i.
  const double depth = 3.0 + 5.0 * (u(rng) + 0.3) / 0.6;
  const Eigen::Vector3d pc_i(u(rng) * depth, u(rng) * depth, depth);
  const Eigen::Vector3d p_bc0(s.ext0[0], s.ext0[1], s.ext0[2]);
  const Eigen::Quaterniond q_wbi(s.pose_i[6], s.pose_i[3], s.pose_i[4], s.pose_i[5]);
  const Eigen::Vector3d pw = q_wbi * (q_bc0 * pc_i + p_bc0) + Eigen::Vector3d(s.pose_i[0], s.pose_i[1], s.pose_i[2]);
  s.inv_depth = 1.0 / depth;
  s.obs_i_left = pc_i / depth;
  s.obs_i_right = projectTo(pw, s.pose_i, s.ext1);
  s.obs_j_left = projectTo(pw, s.pose_j, s.ext0);
  s.obs_j_right = projectTo(pw, s.pose_j, s.ext1);
  return s;
}

const double kSqrtInfo = 458.0 / 1.5;

TEST(ReprojectionFactors, ResidualVanishesAtTrueStates) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    StereoScene s = randomScene(rng);
    Block lam = {s.inv_depth};
    double r[2];
    MonoReprojectionFactor mono(s.obs_i_left, s.obs_j_left, kSqrtInfo);
    const double* pm[4] = {s.pose_i.data(), s.pose_j.data(), s.ext0.data(), lam.data()};
    ASSERT_TRUE(mono.Evaluate(pm, r, nullptr));
    EXPECT_LT(Eigen::Vector2d(r[0], r[1]).norm(), 1e-9);
    StereoReprojectionFactor stereo(s.obs_i_left, s.obs_j_right, kSqrtInfo);
    const double* ps[5] = {s.pose_i.data(), s.pose_j.data(), s.ext0.data(), s.ext1.data(), lam.data()};
    ASSERT_TRUE(stereo.Evaluate(ps, r, nullptr));
    EXPECT_LT(Eigen::Vector2d(r[0], r[1]).norm(), 1e-9);
    StereoSameFrameFactor same(s.obs_i_left, s.obs_i_right, kSqrtInfo);
    const double* pf[3] = {s.ext0.data(), s.ext1.data(), lam.data()};
    ASSERT_TRUE(same.Evaluate(pf, r, nullptr));
    EXPECT_LT(Eigen::Vector2d(r[0], r[1]).norm(), 1e-9);
    // A 1 px error on the right observation shows up as sqrt_info * (1 px / focal) = 1 / sigma.
    const Eigen::Vector3d shifted = s.obs_i_right + Eigen::Vector3d(1.0 / 458.0, 0.0, 0.0);
    StereoSameFrameFactor off(s.obs_i_left, shifted, kSqrtInfo);
    ASSERT_TRUE(off.Evaluate(pf, r, nullptr));
    EXPECT_NEAR(r[0], -1.0 / 1.5, 1e-9);
  }
}

TEST(ReprojectionFactors, SameFrameEqualsStereoWithEqualPoses) {
  std::mt19937 rng(12);
  StereoScene s = randomScene(rng);
  Block lam = {s.inv_depth * 1.1};
  StereoReprojectionFactor stereo(s.obs_i_left, s.obs_i_right, kSqrtInfo);
  StereoSameFrameFactor same(s.obs_i_left, s.obs_i_right, kSqrtInfo);
  double r1[2], r2[2];
  const double* ps[5] = {s.pose_i.data(), s.pose_i.data(), s.ext0.data(), s.ext1.data(), lam.data()};
  const double* pf[3] = {s.ext0.data(), s.ext1.data(), lam.data()};
  ASSERT_TRUE(stereo.Evaluate(ps, r1, nullptr));
  ASSERT_TRUE(same.Evaluate(pf, r2, nullptr));
  EXPECT_GT(std::abs(r1[0]) + std::abs(r1[1]), 1e-3);  // the wrong depth is visible
  EXPECT_NEAR(r1[0], r2[0], 1e-10);
  EXPECT_NEAR(r1[1], r2[1], 1e-10);
}

TEST(ReprojectionFactors, JacobiansMatchCentralDifferences) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> noise(-0.01, 0.01);
  double worst[3] = {0, 0, 0};
  for (int trial = 0; trial < 10; ++trial) {
    StereoScene s = randomScene(rng);
    // Off the true states so that the residuals are not zero.
    Block lam = {s.inv_depth * (1.0 + 10 * noise(rng))};
    const Eigen::Vector3d obs_j(s.obs_j_left.x() + noise(rng), s.obs_j_left.y() + noise(rng), 1.0);
    MonoReprojectionFactor mono(s.obs_i_left, obs_j, kSqrtInfo);
    worst[0] = std::max(worst[0], maxRelativeJacobianError(mono, {s.pose_i, s.pose_j, s.ext0, lam}));
    StereoReprojectionFactor stereo(s.obs_i_left, s.obs_j_right, kSqrtInfo);
    worst[1] = std::max(worst[1], maxRelativeJacobianError(stereo, {s.pose_i, s.pose_j, s.ext0, s.ext1, lam}));
    StereoSameFrameFactor same(s.obs_i_left, s.obs_i_right, kSqrtInfo);
    worst[2] = std::max(worst[2], maxRelativeJacobianError(same, {s.ext0, s.ext1, lam}));
    if (trial < 3) {
      expectGradientCheckerPasses(&mono, {s.pose_i, s.pose_j, s.ext0, lam});
      expectGradientCheckerPasses(&stereo, {s.pose_i, s.pose_j, s.ext0, s.ext1, lam});
      expectGradientCheckerPasses(&same, {s.ext0, s.ext1, lam});
    }
  }
  std::printf("worst relative Jacobian error: mono %.2e, stereo %.2e, same-frame %.2e\n", worst[0], worst[1],
              worst[2]);
}

// An inverse depth and observations in frame j a little off the scene's truth, so that residuals are not zero.
std::tuple<Block, Eigen::Vector3d, Eigen::Vector3d> offTruth(const StereoScene& s, std::mt19937& rng) {
  std::uniform_real_distribution<double> noise(-0.01, 0.01);
  Block lam = {s.inv_depth * (1.0 + 10 * noise(rng))};
  const Eigen::Vector3d obs_l(s.obs_j_left.x() + noise(rng), s.obs_j_left.y() + noise(rng), 1.0);
  const Eigen::Vector3d obs_r(s.obs_j_right.x() + noise(rng), s.obs_j_right.y() + noise(rng), 1.0);
  return {lam, obs_l, obs_r};
}

struct OffTruthScene {
  StereoScene s;
  Block lam;
  Eigen::Vector3d obs_l, obs_r;
};
// n random scenes with their off-truth observations, drawn in turn from one generator seeded with `seed`.
std::vector<OffTruthScene> offTruthScenes(unsigned seed, int n) {
  std::mt19937 rng(seed);
  std::vector<OffTruthScene> out;
  for (int k = 0; k < n; ++k) {
    OffTruthScene o;
    o.s = randomScene(rng);
    std::tie(o.lam, o.obs_l, o.obs_r) = offTruth(o.s, rng);
    out.push_back(o);
  }
  return out;
}

// The stacked pair (left_i -> left_j over left_i -> right_j) is the two factors in one block: same residuals,
// same Jacobian rows (to rounding), zero T_b_c1 rows for the left residual, and central differences to 1e-6.
TEST(ReprojectionFactors, StereoPairStacksMonoAndStereo) {
  double worst = 0.0;
  const std::vector<OffTruthScene> scenes = offTruthScenes(14, 10);
  for (size_t trial = 0; trial < scenes.size(); ++trial) {
    const auto& [s, lam, obs_l, obs_r] = scenes[trial];
    StereoPairFactor pair(s.obs_i_left, obs_l, obs_r, kSqrtInfo);
    MonoReprojectionFactor mono(s.obs_i_left, obs_l, kSqrtInfo);
    StereoReprojectionFactor stereo(s.obs_i_left, obs_r, kSqrtInfo);
    worst = std::max(worst, maxRelativeJacobianError(pair, {s.pose_i, s.pose_j, s.ext0, s.ext1, lam}));
    if (trial < 3) expectGradientCheckerPasses(&pair, {s.pose_i, s.pose_j, s.ext0, s.ext1, lam});

    const double* ps[5] = {s.pose_i.data(), s.pose_j.data(), s.ext0.data(), s.ext1.data(), lam.data()};
    const double* pm[4] = {s.pose_i.data(), s.pose_j.data(), s.ext0.data(), lam.data()};
    RowMat Jp[5], Jm[4], Js[5];
    double* jp[5];
    double* jm[4];
    double* js[5];
    const int sizes[5] = {7, 7, 7, 7, 1};
    for (int b = 0; b < 5; ++b) {
      Jp[b] = RowMat::Constant(4, sizes[b], 99.0);  // garbage: every entry must be written
      Js[b].resize(2, sizes[b]);
      jp[b] = Jp[b].data();
      js[b] = Js[b].data();
    }
    const int mono_block[4] = {0, 1, 2, 4};
    for (int b = 0; b < 4; ++b) {
      Jm[b].resize(2, sizes[mono_block[b]]);
      jm[b] = Jm[b].data();
    }
    double rp[4], rm[2], rs[2];
    ASSERT_TRUE(pair.Evaluate(ps, rp, jp));
    ASSERT_TRUE(mono.Evaluate(pm, rm, jm));
    ASSERT_TRUE(stereo.Evaluate(ps, rs, js));
    EXPECT_GT(std::abs(rp[0]) + std::abs(rp[2]), 1e-3);  // off the true states
    // Same values up to rounding (the shared chain is evaluated once, in another order).
    for (int k = 0; k < 2; ++k) {
      EXPECT_NEAR(rp[k], rm[k], 1e-12 * (1.0 + std::abs(rm[k])));
      EXPECT_NEAR(rp[2 + k], rs[k], 1e-12 * (1.0 + std::abs(rs[k])));
    }
    for (int b = 0; b < 5; ++b)
      EXPECT_LT((Jp[b].bottomRows(2) - Js[b]).norm(), 1e-12 * (1.0 + Js[b].norm())) << "stereo rows, block " << b;
    for (int b = 0; b < 4; ++b)
      EXPECT_LT((Jp[mono_block[b]].topRows(2) - Jm[b]).norm(), 1e-12 * (1.0 + Jm[b].norm()))
          << "mono rows, block " << b;
    EXPECT_EQ(Jp[3].topRows(2).cwiseAbs().maxCoeff(), 0.0);
  }
  EXPECT_LT(worst, 1e-6);
  std::printf("worst relative Jacobian error: stereo pair %.2e\n", worst);
}

// The fixed-extrinsic factors (estimate_extrinsic: false) give the residuals and the pose / depth Jacobians of
// the full factors, and their own Jacobians match central differences.
TEST(ReprojectionFactors, FixedExtrinsicFactorsEqualTheFullOnes) {
  double worst = 0.0;
  const std::vector<OffTruthScene> scenes = offTruthScenes(21, 10);
  for (size_t trial = 0; trial < scenes.size(); ++trial) {
    const auto& [s, lam, obs_l, obs_r] = scenes[trial];
    FixedExtrinsics ext;
    ext.set(0, s.ext0.data());
    ext.set(1, s.ext1.data());
    StereoPairFactor pair(s.obs_i_left, obs_l, obs_r, kSqrtInfo);
    StereoPairFixedExtFactor pair_f(s.obs_i_left, obs_l, obs_r, kSqrtInfo, &ext);
    MonoReprojectionFactor mono(s.obs_i_left, obs_l, kSqrtInfo);
    MonoFixedExtFactor mono_f(s.obs_i_left, obs_l, kSqrtInfo, &ext);
    StereoSameFrameFactor same(s.obs_i_left, obs_r, kSqrtInfo);
    StereoSameFrameFixedExtFactor same_f(s.obs_i_left, obs_r, kSqrtInfo, &ext);
    worst = std::max(worst, maxRelativeJacobianError(pair_f, {s.pose_i, s.pose_j, lam}));
    worst = std::max(worst, maxRelativeJacobianError(mono_f, {s.pose_i, s.pose_j, lam}));
    worst = std::max(worst, maxRelativeJacobianError(same_f, {lam}));
    // Full factor (blocks full_idx) against fixed factor (its blocks in order): residual and Jacobians.
    auto compare = [&](const ceres::CostFunction& full, const std::vector<Block>& full_blocks,
                       const ceres::CostFunction& fixed, const std::vector<int>& full_idx, const char* name) {
      const int nr = full.num_residuals();
      ASSERT_EQ(fixed.num_residuals(), nr);
      std::vector<const double*> pf, px;
      std::vector<RowMat> Jf, Jx;
      std::vector<double*> jf, jx;
      for (const Block& b : full_blocks) {
        pf.push_back(b.data());
        Jf.emplace_back(nr, static_cast<int>(b.size()));
      }
      for (int k : full_idx) {
        px.push_back(full_blocks[k].data());
        Jx.emplace_back(RowMat::Constant(nr, static_cast<int>(full_blocks[k].size()), 99.0));
      }
      for (auto& m : Jf) jf.push_back(m.data());
      for (auto& m : Jx) jx.push_back(m.data());
      std::vector<double> rf(nr), rx(nr);
      ASSERT_TRUE(full.Evaluate(pf.data(), rf.data(), jf.data()));
      ASSERT_TRUE(fixed.Evaluate(px.data(), rx.data(), jx.data()));
      for (int k = 0; k < nr; ++k) EXPECT_NEAR(rx[k], rf[k], 1e-12 * (1.0 + std::abs(rf[k]))) << name;
      for (size_t b = 0; b < full_idx.size(); ++b)
        EXPECT_LT((Jx[b] - Jf[full_idx[b]]).norm(), 1e-12 * (1.0 + Jf[full_idx[b]].norm())) << name << " block " << b;
      std::vector<double> r_only(nr);
      ASSERT_TRUE(fixed.Evaluate(px.data(), r_only.data(), nullptr));  // residuals alone
      for (int k = 0; k < nr; ++k) EXPECT_EQ(r_only[k], rx[k]) << name;
    };
    compare(pair, {s.pose_i, s.pose_j, s.ext0, s.ext1, lam}, pair_f, {0, 1, 4}, "pair");
    compare(mono, {s.pose_i, s.pose_j, s.ext0, lam}, mono_f, {0, 1, 3}, "mono");
    compare(same, {s.ext0, s.ext1, lam}, same_f, {2}, "same frame");
  }
  std::printf("worst relative Jacobian error, fixed-extrinsic factors: %.2e\n", worst);
  EXPECT_LT(worst, 1e-6);
}

// The time-offset factors (estimate_td): observations taken td after the states' times, shifted back along their
// velocities. Frames i and j were re-stamped by td_i, td_j (the td of their arrival): the image was taken
// td_true - td_k after the state. Built on the true scene with measurements moved by that, they vanish at td_true; their
// Jacobians (the td column included) match central differences in every layout; at a given td they equal the plain
// factors on the shifted observations (the estimate_td: false path).
struct TdCase {
  TdObservation meas;  // measured (shifted by td_true along the velocities)
  Eigen::Vector3d true_i, true_l, true_r, true_ri;
};
TdCase tdCase(const StereoScene& s, std::mt19937& rng, double td_true) {
  std::uniform_real_distribution<double> u(-0.5, 0.5);  // normalized-plane velocities [1/s] (~230 px/s)
  TdCase c;
  c.true_i = s.obs_i_left, c.true_l = s.obs_j_left, c.true_r = s.obs_j_right, c.true_ri = s.obs_i_right;
  c.meas.vel_i = Eigen::Vector2d(u(rng), u(rng));
  c.meas.vel_j = Eigen::Vector2d(u(rng), u(rng));
  c.meas.td_i = 0.003, c.meas.td_j = -0.002;  // two frames re-stamped by different estimates
  auto at = [&](const Eigen::Vector3d& p, const Eigen::Vector2d& v, double td_k) {
    return shiftByTd(p, v, td_k - td_true);
  };
  c.meas.pts_i = at(s.obs_i_left, c.meas.vel_i, c.meas.td_i);
  c.meas.pts_l = at(s.obs_j_left, c.meas.vel_j, c.meas.td_j);
  c.meas.pts_r = at(s.obs_j_right, c.meas.vel_j, c.meas.td_j);
  return c;
}

TEST(TimeOffsetFactor, VanishesAtTheTrueOffsetAndJacobiansMatchCentralDifferences) {
  std::mt19937 rng(31);
  const double td_true = 0.012;
  double worst = 0.0, r_at_truth = 0.0, r_at_zero = 0.0;
  for (int trial = 0; trial < 10; ++trial) {
    const StereoScene s = randomScene(rng);
    TdCase c = tdCase(s, rng, td_true);
    FixedExtrinsics ext;
    ext.set(0, s.ext0.data());
    ext.set(1, s.ext1.data());
    TdObservation same_obs = c.meas;  // left_i -> right_i: the right view of frame i, frame i's velocity
    same_obs.pts_r = shiftByTd(s.obs_i_right, c.meas.vel_i, c.meas.td_i - td_true);
    same_obs.vel_j = c.meas.vel_i;
    same_obs.td_j = c.meas.td_i;
    Block lam = {s.inv_depth}, td = {td_true};
    struct Layout {
      VisualKind kind;
      const TdObservation* obs;
      const FixedExtrinsics* ext;
      std::vector<Block> blocks;
    };
    const std::vector<Layout> layouts = {
        {VisualKind::kMono, &c.meas, nullptr, {s.pose_i, s.pose_j, s.ext0, lam, td}},
        {VisualKind::kPair, &c.meas, nullptr, {s.pose_i, s.pose_j, s.ext0, s.ext1, lam, td}},
        {VisualKind::kSameFrame, &same_obs, nullptr, {s.ext0, s.ext1, lam, td}},
        {VisualKind::kMono, &c.meas, &ext, {s.pose_i, s.pose_j, lam, td}},
        {VisualKind::kPair, &c.meas, &ext, {s.pose_i, s.pose_j, lam, td}},
        {VisualKind::kSameFrame, &same_obs, &ext, {lam, td}}};
    for (const Layout& l : layouts) {
      const TimeOffsetFactor f(l.kind, *l.obs, kSqrtInfo, l.ext);
      ASSERT_EQ(f.parameter_block_sizes().size(), l.blocks.size());
      std::vector<Block> b = l.blocks;
      std::vector<const double*> ptr;
      for (const Block& x : b) ptr.push_back(x.data());
      double r[4];
      ASSERT_TRUE(f.Evaluate(ptr.data(), r, nullptr));
      r_at_truth = std::max(r_at_truth, Eigen::Map<Eigen::VectorXd>(r, f.num_residuals()).norm());
      b.back()[0] = 0.0;  // td = 0: the shift is missing
      ptr.back() = b.back().data();
      ASSERT_TRUE(f.Evaluate(ptr.data(), r, nullptr));
      if (l.kind != VisualKind::kSameFrame)
        r_at_zero = std::max(r_at_zero, Eigen::Map<Eigen::VectorXd>(r, f.num_residuals()).norm());
      // Off the truth (depth, td) so that the residual is not zero.
      b = l.blocks;
      b[b.size() - 2][0] *= 1.05;
      b.back()[0] = -0.02;
      worst = std::max(worst, maxRelativeJacobianError(f, b));
      if (trial < 2) expectGradientCheckerPasses(&f, b);
    }
  }
  std::printf("time-offset factors: residual at td_true %.2e, at td = 0 %.2f (sqrt-info units); worst relative "
              "Jacobian error %.2e\n", r_at_truth, r_at_zero, worst);
  EXPECT_LT(r_at_truth, 1e-9);
  EXPECT_GT(r_at_zero, 1.0);  // 12 ms at these velocities is over 1 sigma
  EXPECT_LT(worst, 1e-6);
}

// The window solver's path (right_tangent_cost.h) against Evaluate: the same residuals, the same Jacobians of the
// scalar blocks, and for each 7-dim block [J_p, J_theta quatAmbientRotJacobian(q)] equal to the ambient Jacobian.
double rightPathError(const ceres::CostFunction& f, const RightTangentCost& right, const std::vector<Block>& blocks) {
  const int nr = f.num_residuals();
  std::vector<const double*> ptr;
  std::vector<RigidPose> poses(blocks.size());
  std::vector<const RigidPose*> pose_ptr;
  std::vector<RowMat> Ja, Jr;
  std::vector<double*> ja, jr;
  for (size_t k = 0; k < blocks.size(); ++k) {
    const Block& b = blocks[k];
    ptr.push_back(b.data());
    const bool is_pose = b.size() == 7;
    if (is_pose) poses[k] = RigidPose(b.data());
    pose_ptr.push_back(is_pose ? &poses[k] : nullptr);
    Ja.emplace_back(RowMat::Constant(nr, static_cast<int>(b.size()), 99.0));
    Jr.emplace_back(RowMat::Constant(nr, is_pose ? 6 : static_cast<int>(b.size()), 99.0));
  }
  for (auto& m : Ja) ja.push_back(m.data());
  for (auto& m : Jr) jr.push_back(m.data());
  std::vector<double> ra(nr), rr(nr), r_only(nr);
  EXPECT_TRUE(f.Evaluate(ptr.data(), ra.data(), ja.data()));
  EXPECT_TRUE(right.evaluateRight(pose_ptr.data(), ptr.data(), rr.data(), jr.data()));
  EXPECT_TRUE(right.evaluateRight(pose_ptr.data(), ptr.data(), r_only.data(), nullptr));
  double worst = 0.0;
  for (int k = 0; k < nr; ++k) {
    worst = std::max(worst, std::abs(rr[k] - ra[k]) / (1.0 + std::abs(ra[k])));
    EXPECT_EQ(r_only[k], rr[k]);
  }
  for (size_t k = 0; k < blocks.size(); ++k) {
    RowMat mapped = Jr[k];
    if (blocks[k].size() == 7) {
      mapped.resize(nr, 7);
      mapped.leftCols(3) = Jr[k].leftCols(3);
      mapped.rightCols(4) = Jr[k].rightCols(3) * quatAmbientRotJacobian(poses[k].q);
    }
    worst = std::max(worst, (mapped - Ja[k]).norm() / (1.0 + Ja[k].norm()));
  }
  return worst;
}

TEST(RightTangentCost, EveryVisualFactorGivesEvaluatesResidualsAndJacobians) {
  std::mt19937 rng(33);
  double worst = 0.0;
  int checked = 0;
  for (int trial = 0; trial < 10; ++trial) {
    const StereoScene s = randomScene(rng);
    const TdCase c = tdCase(s, rng, 0.012);
    FixedExtrinsics ext;
    ext.set(0, s.ext0.data());
    ext.set(1, s.ext1.data());
    const Block lam = {s.inv_depth * 1.05}, td = {-0.02};
    auto check = [&](const auto& f, const std::vector<Block>& blocks) {
      ASSERT_EQ(f.parameter_block_sizes().size(), blocks.size());
      const ceres::CostFunction& cost = f;
      worst = std::max(worst, rightPathError(cost, f, blocks));
      ++checked;
    };
    check(MonoReprojectionFactor(s.obs_i_left, s.obs_j_left, kSqrtInfo), {s.pose_i, s.pose_j, s.ext0, lam});
    check(MonoFixedExtFactor(s.obs_i_left, s.obs_j_left, kSqrtInfo, &ext), {s.pose_i, s.pose_j, lam});
    check(StereoSameFrameFactor(s.obs_i_left, s.obs_i_right, kSqrtInfo), {s.ext0, s.ext1, lam});
    check(StereoSameFrameFixedExtFactor(s.obs_i_left, s.obs_i_right, kSqrtInfo, &ext), {lam});
    check(StereoPairFactor(s.obs_i_left, s.obs_j_left, s.obs_j_right, kSqrtInfo),
          {s.pose_i, s.pose_j, s.ext0, s.ext1, lam});
    check(StereoPairFixedExtFactor(s.obs_i_left, s.obs_j_left, s.obs_j_right, kSqrtInfo, &ext),
          {s.pose_i, s.pose_j, lam});
    check(TimeOffsetFactor(VisualKind::kMono, c.meas, kSqrtInfo, nullptr), {s.pose_i, s.pose_j, s.ext0, lam, td});
    check(TimeOffsetFactor(VisualKind::kPair, c.meas, kSqrtInfo, nullptr),
          {s.pose_i, s.pose_j, s.ext0, s.ext1, lam, td});
    check(TimeOffsetFactor(VisualKind::kSameFrame, c.meas, kSqrtInfo, nullptr), {s.ext0, s.ext1, lam, td});
    check(TimeOffsetFactor(VisualKind::kMono, c.meas, kSqrtInfo, &ext), {s.pose_i, s.pose_j, lam, td});
    check(TimeOffsetFactor(VisualKind::kPair, c.meas, kSqrtInfo, &ext), {s.pose_i, s.pose_j, lam, td});
    check(TimeOffsetFactor(VisualKind::kSameFrame, c.meas, kSqrtInfo, &ext), {lam, td});
  }
  std::printf("right-tangent path: %d factor evaluations, worst relative difference to Evaluate %.2e\n", checked,
              worst);
  EXPECT_EQ(checked, 120);
  EXPECT_LT(worst, 1e-12);
}

TEST(TimeOffsetFactor, EqualsThePlainFactorsOnShiftedObservations) {
  std::mt19937 rng(32);
  for (int trial = 0; trial < 5; ++trial) {
    const StereoScene s = randomScene(rng);
    const TdCase c = tdCase(s, rng, 0.008);
    const double td = -0.004;  // any value: the plain factors see the observations shifted by it
    Block lam = {s.inv_depth * 1.1}, tdb = {td};
    const TimeOffsetFactor pair_td(VisualKind::kPair, c.meas, kSqrtInfo, nullptr);
    const double dti = td - c.meas.td_i, dtj = td - c.meas.td_j;
    const StereoPairFactor pair(shiftByTd(c.meas.pts_i, c.meas.vel_i, dti), shiftByTd(c.meas.pts_l, c.meas.vel_j, dtj),
                                shiftByTd(c.meas.pts_r, c.meas.vel_j, dtj), kSqrtInfo);
    const double* p_td[6] = {s.pose_i.data(), s.pose_j.data(), s.ext0.data(), s.ext1.data(), lam.data(), tdb.data()};
    RowMat J_td[6], J[5];
    double* j_td[6];
    double* j[5];
    const int sizes[6] = {7, 7, 7, 7, 1, 1};
    for (int k = 0; k < 6; ++k) J_td[k].resize(4, sizes[k]), j_td[k] = J_td[k].data();
    for (int k = 0; k < 5; ++k) J[k].resize(4, sizes[k]), j[k] = J[k].data();
    double r_td[4], r[4];
    ASSERT_TRUE(pair_td.Evaluate(p_td, r_td, j_td));
    ASSERT_TRUE(pair.Evaluate(p_td, r, j));
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(r_td[k], r[k], 1e-12 * (1.0 + std::abs(r[k])));
    for (int k = 0; k < 5; ++k) EXPECT_LT((J_td[k] - J[k]).norm(), 1e-12 * (1.0 + J[k].norm())) << "block " << k;
  }
}

// The image velocity that shifts an observation by td (ImageMotion, time_offset.h), predicted from a frame's body
// rate (gyro - b_g), velocity and the landmark, equals the central difference of the landmark's projection as the
// body moves on with that rate and velocity; on a second frame, through the landmark anchored in the first.
TEST(ImageMotion, VelocityMatchesTheDifferenceOfTheProjection) {
  std::mt19937 rng(33);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const vins_core::StereoCalib calib = vins_sim::simCalib();
  double worst = 0.0;
  for (int trial = 0; trial < 10; ++trial) {
    SlidingWindow w(2, calib);
    const Eigen::Vector3d bg(0.01 * u(rng), 0.01 * u(rng), 0.01 * u(rng));
    std::vector<Eigen::Vector3d> v(2), omega(2);
    for (int k = 0; k < 2; ++k) {
      const Eigen::Quaterniond q = Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * u(rng), Eigen::Vector3d::UnitZ()) *
                                                      Eigen::AngleAxisd(0.2 * u(rng), Eigen::Vector3d::UnitX()));
      setPose(w.pose(k), Eigen::Vector3d(u(rng), u(rng), 1.0 + 0.1 * k), q);
      v[k] = Eigen::Vector3d(u(rng), u(rng), 0.5 * u(rng));
      omega[k] = Eigen::Vector3d(u(rng), u(rng), u(rng));
      Eigen::Map<Eigen::Vector3d>(w.speedBias(k)) = v[k];
      Eigen::Map<Eigen::Vector3d>(w.speedBias(k) + 6) = bg;
      w.setGyro(k, omega[k] + bg);  // raw: rate plus bias
    }
    w.setFrames(2);
    const WindowPoses P = w.poses(1);
    const Eigen::Vector3d X = P.p_w_c(0, 0) + P.R_w_c(0, 0) * Eigen::Vector3d(0.3 * u(rng), 0.3 * u(rng), 3.0);
    auto project = [&](int k, double dt) {  // left camera of frame k moved on by dt with its rate and velocity
      const Eigen::Matrix3d R = P.R[k] * Eigen::AngleAxisd(omega[k].norm() * dt, omega[k].normalized()).matrix();
      const Eigen::Vector3d p = P.p[k] + v[k] * dt;
      const Eigen::Vector3d pc = (R * P.R_b_c[0]).transpose() * (X - (R * P.p_b_c[0] + p));
      return Eigen::Vector2d(pc.x() / pc.z(), pc.y() / pc.z());
    };
    Landmark lm;
    lm.start_frame = 0;
    lm.obs.resize(2);
    const Eigen::Vector2d z0 = project(0, 0.0);
    lm.obs[0].left = Eigen::Vector3d(z0.x(), z0.y(), 1.0);
    lm.inv_depth = 1.0 / (P.R_w_c(0, 0).transpose() * (X - P.p_w_c(0, 0))).z();
    const ImageMotion m(w, 1);
    const double h = 1e-5;
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector2d numeric = (project(k, h) - project(k, -h)) / (2 * h);
      worst = std::max(worst, (m.velocity(lm, k) - numeric).norm() / numeric.norm());
    }
  }
  std::printf("predicted image velocity vs central difference: worst relative error %.2e\n", worst);
  EXPECT_LT(worst, 1e-6);
}

// ImageMotion keeps the last landmark's anchor point: asking for two landmarks in turn, and for one whose depth
// changed in place (the same object, as after a solve), gives what a fresh ImageMotion gives for each.
TEST(ImageMotion, AnchorMemoFollowsTheLandmarkAskedFor) {
  const vins_core::StereoCalib calib = vins_sim::simCalib();
  SlidingWindow w(3, calib);
  for (int k = 0; k < 3; ++k) {
    setPose(w.pose(k), Eigen::Vector3d(0.1 * k, 0.05 * k, 1.0),
            Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * k, Eigen::Vector3d::UnitZ())));
    Eigen::Map<Eigen::Vector3d>(w.speedBias(k)) = Eigen::Vector3d(0.5, -0.2, 0.1 * k);
    w.setGyro(k, Eigen::Vector3d(0.3, -0.1 * k, 0.2));
  }
  w.setFrames(3);
  auto landmark = [](int start, double x, double inv_depth) {
    Landmark lm;
    lm.start_frame = start;
    lm.obs.resize(3 - start);
    lm.obs[0].left = Eigen::Vector3d(x, -0.1, 1.0);
    lm.inv_depth = inv_depth;
    return lm;
  };
  Landmark a = landmark(0, 0.2, 0.4), b = landmark(1, -0.3, 0.25);
  const ImageMotion m(w, 2);
  auto fresh = [&](const Landmark& lm, size_t o) { return ImageMotion(w, 2).velocity(lm, o); };
  for (size_t o = 0; o < 2; ++o) {
    EXPECT_EQ(m.velocity(a, o), fresh(a, o));
    EXPECT_EQ(m.velocity(b, o), fresh(b, o));
  }
  a.inv_depth = 0.5;  // moved by a solve: the memo must not return the old point
  EXPECT_EQ(m.velocity(a, 1), fresh(a, 1));
  EXPECT_NE(m.velocity(a, 1), ImageMotion(w, 2).velocity(landmark(0, 0.2, 0.4), 1));
}

// The local BA's pool hands the same objects out again after restart(), re-set with the new measurement.
// The initializer's bias prior: zero at its centre, one sigma gives a unit residual, Jacobian vs differences; the
// holder centres it on the oldest frame's biases as they stand when armed.
TEST(BiasPriorFactor, UnitResidualAtOneSigmaAndJacobianMatchesCentralDifferences) {
  std::vector<double> sb = {0.3, -0.2, 0.1, 0.05, -0.02, 0.01, 0.002, 0.003, -0.001};
  InitialBiasPrior prior(0.1, 0.01);
  prior.arm(sb.data());
  ASSERT_TRUE(prior.armed());
  std::unique_ptr<ceres::CostFunction> f(prior.newFactor());
  std::vector<double> moved = sb;
  moved[0] += 5.0;   // speed: not part of the prior
  moved[3] += 0.1;   // b_a x by one sigma
  moved[8] -= 0.02;  // b_g z by two sigma
  Eigen::Matrix<double, 6, 1> r0, r1;
  const double* p0[] = {sb.data()};
  const double* p1[] = {moved.data()};
  ASSERT_TRUE(f->Evaluate(p0, r0.data(), nullptr));
  ASSERT_TRUE(f->Evaluate(p1, r1.data(), nullptr));
  EXPECT_LT(r0.norm(), 1e-12);
  Eigen::Matrix<double, 6, 1> expect;
  expect << 1.0, 0, 0, 0, 0, -2.0;
  EXPECT_LT((r1 - expect).norm(), 1e-9) << r1.transpose();
  const double err = vins_test::maxRelativeJacobianError(*f, {moved});
  std::printf("bias prior: relative Jacobian error %.2e\n", err);
  EXPECT_LT(err, 1e-6);
  prior.disarm();
  EXPECT_FALSE(prior.armed());
}

// The extrinsic prior: zero at the guess; a translation of one sigma along x and a rotation of two sigma about z
// give residuals 1 and 2; Jacobian vs central differences through the pose manifold.
TEST(ExtrinsicPriorFactor, UnitResidualAtOneSigmaAndJacobianMatchesCentralDifferences) {
  const Eigen::Quaterniond q0 = Eigen::Quaterniond(Eigen::AngleAxisd(1.2, Eigen::Vector3d(1, 2, -1).normalized()));
  std::vector<double> T0 = {-0.02, -0.06, 0.01, q0.x(), q0.y(), q0.z(), q0.w()};
  const double sigma_t = 0.02, sigma_r = 1.0 * M_PI / 180.0;
  ExtrinsicPriorFactor f(T0.data(), sigma_t, sigma_r);
  // Minus(y, x0) = Log(y x0^-1): the rotation is applied on the left, about a world (body) axis.
  const Eigen::Quaterniond q1 = Eigen::AngleAxisd(2.0 * sigma_r, Eigen::Vector3d::UnitZ()) * q0;
  std::vector<double> T1 = {T0[0] + sigma_t, T0[1], T0[2], q1.x(), q1.y(), q1.z(), q1.w()};
  Eigen::Matrix<double, 6, 1> r0, r1;
  const double* p0[] = {T0.data()};
  const double* p1[] = {T1.data()};
  ASSERT_TRUE(f.Evaluate(p0, r0.data(), nullptr));
  ASSERT_TRUE(f.Evaluate(p1, r1.data(), nullptr));
  EXPECT_LT(r0.norm(), 1e-12);
  Eigen::Matrix<double, 6, 1> expect;
  expect << 1.0, 0, 0, 0, 0, 2.0;
  EXPECT_LT((r1 - expect).norm(), 1e-6) << r1.transpose();
  const double err = vins_test::maxRelativeJacobianError(f, {T1});
  std::printf("extrinsic prior: residual at (1 sigma, 2 sigma) %s; relative Jacobian error %.2e\n",
              "(1, 0, 0, 0, 0, 2)", err);
  EXPECT_LT(err, 1e-6);
}

TEST(ReprojectionFactors, PoolReusesAndResetsFactors) {
  std::mt19937 rng(15);
  StereoScene s = randomScene(rng);
  Block lam = {s.inv_depth};
  FactorPool<StereoPairFactor> pool;
  const Eigen::Vector3d off = s.obs_j_left + Eigen::Vector3d(1.0 / 458.0, 0.0, 0.0);  // 1 px to the right
  StereoPairFactor* a = pool.get(s.obs_i_left, off, s.obs_j_right, kSqrtInfo);
  StereoPairFactor* b = pool.get(s.obs_i_left, s.obs_j_left, s.obs_j_right, kSqrtInfo);
  EXPECT_NE(a, b);
  const double* ps[5] = {s.pose_i.data(), s.pose_j.data(), s.ext0.data(), s.ext1.data(), lam.data()};
  double r[4];
  ASSERT_TRUE(a->Evaluate(ps, r, nullptr));
  EXPECT_NEAR(r[0], -1.0 / 1.5, 1e-9);
  pool.restart();
  EXPECT_EQ(pool.get(s.obs_i_left, s.obs_j_left, s.obs_j_right, kSqrtInfo), a);  // no allocation
  EXPECT_EQ(pool.size(), 2u);
  ASSERT_TRUE(a->Evaluate(ps, r, nullptr));
  EXPECT_LT(Eigen::Vector4d(r[0], r[1], r[2], r[3]).norm(), 1e-9);  // the new measurement, exact
  pool.get(s.obs_i_left, s.obs_j_left, s.obs_j_right, kSqrtInfo);
  pool.get(s.obs_i_left, s.obs_j_left, s.obs_j_right, kSqrtInfo);
  EXPECT_EQ(pool.size(), 3u);  // grows only past its size
}

TEST(PoseManifold, MinusJacobianMatchesCentralDifferences) {
  std::mt19937 rng(14);
  const PoseManifold manifold;
  for (int trial = 0; trial < 20; ++trial) {
    Block x0 = randomPose(rng);
    std::normal_distribution<double> n(0.0, 0.4);
    double d[6] = {n(rng), n(rng), n(rng), n(rng), n(rng), n(rng)};
    Block y(7);
    manifold.Plus(x0.data(), d, y.data());
    const Eigen::Matrix<double, 6, 7> J = poseMinusJacobian(y.data(), x0.data());
    // Along the tangent of y: d Minus(Plus(y, e), x0) / d e = J * PlusJacobian(y).
    Eigen::Matrix<double, 7, 6, Eigen::RowMajor> P;
    manifold.PlusJacobian(y.data(), P.data());
    Eigen::Matrix<double, 6, 6> J_num;
    const double h = 1e-6;
    for (int k = 0; k < 6; ++k) {
      double e[6] = {0, 0, 0, 0, 0, 0};
      Block yp(7), ym(7);
      e[k] = h;
      manifold.Plus(y.data(), e, yp.data());
      e[k] = -h;
      manifold.Plus(y.data(), e, ym.data());
      Eigen::Matrix<double, 6, 1> dp, dm;
      manifold.Minus(yp.data(), x0.data(), dp.data());
      manifold.Minus(ym.data(), x0.data(), dm.data());
      J_num.col(k) = (dp - dm) / (2 * h);
    }
    const Eigen::Matrix<double, 6, 6> J_an = J * P;
    EXPECT_LT((J_an - J_num).norm() / J_num.norm(), 1e-6) << J_an << "\n\n" << J_num;
  }
}

TEST(MathUtils, AmbientRotationJacobianIsTheTangentDerivative) {
  // quatAmbientRotJacobian(q) * PlusJacobian = d theta_right / d tangent = 2 R^T for EigenQuaternionManifold.
  std::mt19937 rng(15);
  const ceres::EigenQuaternionManifold m;
  for (int trial = 0; trial < 5; ++trial) {
    Block x = randomPose(rng);
    const Eigen::Quaterniond q(x[6], x[3], x[4], x[5]);
    Eigen::Matrix<double, 4, 3, Eigen::RowMajor> P;
    m.PlusJacobian(x.data() + 3, P.data());
    const Eigen::Matrix3d D = quatAmbientRotJacobian(q) * P;
    EXPECT_LT((D - 2.0 * q.toRotationMatrix().transpose()).norm(), 1e-12);
    EXPECT_LT((quatAmbientRotJacobian(q) * Eigen::Vector4d(q.x(), q.y(), q.z(), q.w())).norm(), 1e-12);
  }
}

TEST(MathUtils, YawPitchRollRoundTripAndGravityAlignment) {
  std::mt19937 rng(16);
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d ypr(2.5 * u(rng), u(rng), 2.5 * u(rng));
    EXPECT_LT((yawPitchRoll(rotationFromYawPitchRoll(ypr)) - ypr).norm(), 1e-12);
    // Gravity seen in some camera frame: the aligned rotation maps it onto +z with zero yaw.
    const Eigen::Vector3d g_c = rotationFromYawPitchRoll(ypr).transpose() * Eigen::Vector3d(0, 0, 9.81);
    const Eigen::Matrix3d R = gravityAlignedRotation(g_c);
    EXPECT_LT((R * g_c - Eigen::Vector3d(0, 0, 9.81)).norm(), 1e-9);
    EXPECT_NEAR(yawPitchRoll(R).x(), 0.0, 1e-12);
    EXPECT_LT((R * R.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    // exp / log are inverse, and deltaQ agrees with expQ to second order.
    const Eigen::Vector3d phi = 0.5 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    EXPECT_LT((logQ(expQ(phi)) - phi).norm(), 1e-12);
    EXPECT_LT(logQ(expQ(1e-3 * phi).inverse() * deltaQ(1e-3 * phi)).norm(), 1e-8);
  }
  // Right Jacobian: Exp(phi + d) = Exp(phi) Exp(Jr d) to first order.
  const Eigen::Vector3d phi(0.3, -0.5, 0.2), d(1e-6, -2e-6, 1.5e-6);
  EXPECT_LT((logQ(expQ(phi).inverse() * expQ(phi + d)) - rightJacobianSO3(phi) * d).norm(), 1e-11);
}

}  // namespace
}  // namespace vins_estimator
