// Marginalization (eq. 18 prior): on a linear-Gaussian problem the solution with the prior equals the full
// solution (issue 5: to 1e-6), also after chaining two marginalizations; the prior factor's Jacobians on pose
// blocks against central differences; bad use is refused with a message.
#include <cstdio>
#include <memory>
#include <random>
#include <unordered_map>
#include <vector>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "vins_estimator/factors/imu_factor.h"
#include "vins_estimator/factors/pose_manifold.h"
#include "vins_estimator/factors/reprojection_factor.h"
#include "jacobian_check.h"
#include "vins_estimator/marginalization.h"
#include "vins_estimator/math_utils.h"
#include "vins_estimator/window_system.h"

namespace vins_estimator {
namespace {

using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// r = sum_k A_k x_k - z: a linear-Gaussian measurement of some blocks.
class LinearCost : public ceres::CostFunction {
 public:
  LinearCost(std::vector<Eigen::MatrixXd> A, Eigen::VectorXd z) : A_(std::move(A)), z_(std::move(z)) {
    set_num_residuals(static_cast<int>(z_.size()));
    for (const auto& a : A_) mutable_parameter_block_sizes()->push_back(static_cast<int>(a.cols()));
  }
  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override {
    Eigen::Map<Eigen::VectorXd> r(residuals, z_.size());
    r = -z_;
    for (size_t k = 0; k < A_.size(); ++k) {
      r += A_[k] * Eigen::Map<const Eigen::VectorXd>(x[k], A_[k].cols());
      if (jacobians && jacobians[k]) {
        Eigen::Map<RowMat>(jacobians[k], A_[k].rows(), A_[k].cols()) = A_[k];
      }
    }
    return true;
  }

 private:
  std::vector<Eigen::MatrixXd> A_;
  Eigen::VectorXd z_;
};

struct LinearProblem {
  // Blocks a(3), b(2), c(3), d(1); factors by the indices of the blocks they touch.
  std::vector<int> sizes;
  std::vector<std::vector<int>> touches;
  std::vector<std::vector<Eigen::MatrixXd>> A;
  std::vector<Eigen::VectorXd> z;
  explicit LinearProblem(unsigned seed, std::vector<int> block_sizes = {3, 2, 3, 1},
                         std::vector<std::vector<int>> factor_blocks = {{0}, {0, 1}, {0, 2}, {1, 2}, {2, 3}, {3}, {1, 3}, {1}})
      : sizes(std::move(block_sizes)), touches(std::move(factor_blocks)) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0.0, 1.0);
    for (const auto& t : touches) {
      const int rows = 3;
      std::vector<Eigen::MatrixXd> a;
      for (int b : t) {
        Eigen::MatrixXd m(rows, sizes[b]);
        for (int i = 0; i < m.size(); ++i) m.data()[i] = n(rng);
        a.push_back(m);
      }
      A.push_back(a);
      Eigen::VectorXd zz(rows);
      for (int i = 0; i < rows; ++i) zz(i) = n(rng);
      z.push_back(zz);
    }
  }
  ceres::CostFunction* cost(size_t f) const { return new LinearCost(A[f], z[f]); }
};

// Adds the factors of lp that touch block a (index 0) to info, with a in their drop set; returns the others.
std::vector<size_t> addFactorsDroppingBlockA(const LinearProblem& lp, std::vector<std::vector<double>>& x,
                                             MarginalizationInfo* info) {
  std::vector<size_t> rest;
  for (size_t f = 0; f < lp.touches.size(); ++f) {
    const auto& t = lp.touches[f];
    if (std::find(t.begin(), t.end(), 0) == t.end()) {
      rest.push_back(f);
      continue;
    }
    std::vector<double*> blocks;
    std::vector<int> drop;
    for (size_t k = 0; k < t.size(); ++k) {
      blocks.push_back(x[t[k]].data());
      if (t[k] == 0) drop.push_back(static_cast<int>(k));
    }
    info->addResidualBlock(ResidualBlockInfo(lp.cost(f), nullptr, blocks, drop));
  }
  return rest;
}

// Dense QR run to the tolerance floor: the tests compare solutions, not solver speed.
ceres::Solver::Options exactOptions(int max_iterations) {
  ceres::Solver::Options opts;
  opts.linear_solver_type = ceres::DENSE_QR;
  opts.function_tolerance = opts.gradient_tolerance = opts.parameter_tolerance = 1e-16;
  opts.max_num_iterations = max_iterations;
  return opts;
}

void solve(ceres::Problem& problem) {
  const ceres::Solver::Options opts = exactOptions(20);
  ceres::Solver::Summary summary;
  ceres::Solve(opts, &problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
}

using Blocks = std::vector<std::vector<double>>;

// The full problem of lp solved from x.
Blocks solveFull(const LinearProblem& lp, Blocks x) {
  ceres::Problem problem;
  for (size_t f = 0; f < lp.touches.size(); ++f) {
    std::vector<double*> blocks;
    for (int b : lp.touches[f]) blocks.push_back(x[b].data());
    problem.AddResidualBlock(lp.cost(f), nullptr, blocks);
  }
  solve(problem);
  return x;
}

// The prior of info (linearized on the blocks of x) and the factors `rest` of lp, solved from x.
Blocks solveWithPrior(const std::shared_ptr<MarginalizationInfo>& info, const LinearProblem& lp,
                      const std::vector<size_t>& rest, const Blocks& x) {
  Blocks y = x;
  std::unordered_map<long, double*> to_y;
  for (size_t b = 0; b < x.size(); ++b) to_y[reinterpret_cast<long>(x[b].data())] = y[b].data();
  ceres::Problem problem;
  problem.AddResidualBlock(new MarginalizationFactor(info), nullptr, info->getParameterBlocks(to_y));
  for (size_t f : rest) {
    std::vector<double*> blocks;
    for (int b : lp.touches[f]) blocks.push_back(y[b].data());
    problem.AddResidualBlock(lp.cost(f), nullptr, blocks);
  }
  solve(problem);
  return y;
}

TEST(Marginalization, LinearGaussianPriorReproducesTheFullSolution) {
  const LinearProblem lp(3);
  const Blocks full = solveFull(lp, {{0, 0, 0}, {0, 0}, {0, 0, 0}, {0}});

  // Linearize at an arbitrary point (the prior is exact for a linear problem), drop block a.
  std::vector<std::vector<double>> x = {{0.3, -1.0, 2.0}, {0.5, 0.1}, {-0.2, 0.7, 1.1}, {0.9}};
  auto info = std::make_shared<MarginalizationInfo>();
  const std::vector<size_t> rest = addFactorsDroppingBlockA(lp, x, info.get());
  info->preMarginalize();
  info->marginalize();
  ASSERT_TRUE(info->valid);
  EXPECT_EQ(info->m, 3);
  EXPECT_EQ(info->n, 5);  // b and c remain in the prior
  std::unordered_map<long, double*> shift;
  for (auto& b : x) shift[reinterpret_cast<long>(b.data())] = b.data();
  const std::vector<double*> kept = info->getParameterBlocks(shift);
  ASSERT_EQ(kept.size(), 2u);

  // Second step: drop b from (prior, remaining factors on b) - chaining as the window does.
  auto info2 = std::make_shared<MarginalizationInfo>();
  {
    std::vector<int> drop;
    for (size_t k = 0; k < kept.size(); ++k)
      if (kept[k] == x[1].data()) drop.push_back(static_cast<int>(k));
    info2->addResidualBlock(ResidualBlockInfo(new MarginalizationFactor(info), nullptr, kept, drop));
  }
  std::vector<size_t> rest2;
  for (size_t f : rest) {
    const auto& t = lp.touches[f];
    std::vector<double*> blocks;
    std::vector<int> drop;
    for (size_t k = 0; k < t.size(); ++k) {
      blocks.push_back(x[t[k]].data());
      if (t[k] == 1) drop.push_back(static_cast<int>(k));
    }
    if (drop.empty()) {
      rest2.push_back(f);
      continue;
    }
    info2->addResidualBlock(ResidualBlockInfo(lp.cost(f), nullptr, blocks, drop));
  }
  info2->preMarginalize();
  info2->marginalize();
  ASSERT_TRUE(info2->valid);
  const std::vector<double*> kept2 = info2->getParameterBlocks(shift);

  // Solve with the first prior, and with the chained prior.
  const Blocks x1 = solveWithPrior(info, lp, rest, x);
  const Blocks x2 = solveWithPrior(info2, lp, rest2, x);
  double worst1 = 0.0, worst2 = 0.0;
  for (int b = 1; b < 4; ++b)
    for (size_t i = 0; i < full[b].size(); ++i) {
      worst1 = std::max(worst1, std::abs(x1[b][i] - full[b][i]));
      if (b >= 2) worst2 = std::max(worst2, std::abs(x2[b][i] - full[b][i]));
    }
  std::printf("max |x_prior - x_full|: one step %.2e, chained %.2e\n", worst1, worst2);
  EXPECT_LT(worst1, 1e-6);
  EXPECT_LT(worst2, 1e-6);
  (void)kept2;
}

// Dropped scalar blocks (inverse-depth-like, eliminated first through the diagonal of H) next to a dropped
// 3-dim block that couples them: still the full solution.
TEST(Marginalization, LinearGaussianWithDroppedScalarBlocks) {
  // Blocks: 0 = P (3, dropped), 1..4 = scalars (dropped), 5 = K1 (2), 6 = K2 (3), 7 = s (1, kept scalar).
  const LinearProblem lp(9, {3, 1, 1, 1, 1, 2, 3, 1},
                         {{0}, {0, 1, 5}, {0, 2, 6}, {0, 3, 5}, {0, 4, 7}, {1, 6}, {2, 7}, {5, 6}, {6}, {7, 5}, {3}});
  const std::vector<bool> dropped = {true, true, true, true, true, false, false, false};
  Blocks zero, x;
  for (int sz : lp.sizes) {
    zero.emplace_back(sz, 0.0);
    x.emplace_back(sz, 0.5);
  }
  const Blocks full = solveFull(lp, zero);
  auto info = std::make_shared<MarginalizationInfo>();
  std::vector<size_t> rest;
  for (size_t f = 0; f < lp.touches.size(); ++f) {
    std::vector<double*> blocks;
    std::vector<int> drop;
    for (size_t k = 0; k < lp.touches[f].size(); ++k) {
      blocks.push_back(x[lp.touches[f][k]].data());
      if (dropped[lp.touches[f][k]]) drop.push_back(static_cast<int>(k));
    }
    if (drop.empty()) {
      rest.push_back(f);
    } else {
      info->addResidualBlock(ResidualBlockInfo(lp.cost(f), nullptr, blocks, drop));
    }
  }
  info->preMarginalize();
  info->marginalize();
  ASSERT_TRUE(info->valid);
  EXPECT_EQ(info->m, 7);
  EXPECT_EQ(info->n, 6);
  const Blocks y = solveWithPrior(info, lp, rest, x);
  double worst = 0.0;
  for (int b = 5; b < 8; ++b)
    for (size_t i = 0; i < y[b].size(); ++i) worst = std::max(worst, std::abs(y[b][i] - full[b][i]));
  std::printf("with dropped scalars: max |x_prior - x_full| %.2e\n", worst);
  EXPECT_LT(worst, 1e-6);
}

// Pose-like blocks: the prior's ambient Jacobians (Minus Jacobian chain) against central differences
// through PoseManifold, away from the linearization point and across a quaternion sign flip.
TEST(Marginalization, PriorFactorJacobiansOnPoseBlocks) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  vins_core::ImuNoise noise;
  noise.acc_n = 0.08;
  noise.gyr_n = 0.004;
  noise.acc_w = 4e-4;
  noise.gyr_w = 2e-5;
  ImuPreintegration pre(Eigen::Vector3d(0.1, 0.2, 9.8), Eigen::Vector3d(0.1, -0.2, 0.3), Eigen::Vector3d::Zero(),
                        Eigen::Vector3d::Zero(), noise);
  for (int k = 0; k < 20; ++k) pre.push(0.005, Eigen::Vector3d(0.1 * n(rng), 0.2, 9.8), Eigen::Vector3d(0.1, -0.2, 0.3));
  const Eigen::Quaterniond q0 = expQ(Eigen::Vector3d(0.2, -0.1, 0.4)), q1 = expQ(Eigen::Vector3d(0.25, -0.1, 0.5));
  std::vector<double> pose0 = {0, 0, 0, q0.x(), q0.y(), q0.z(), q0.w()};
  std::vector<double> pose1 = {0.1, 0.02, 0.0, q1.x(), q1.y(), q1.z(), q1.w()};
  std::vector<double> sb0 = {1, 0, 0, 0, 0, 0, 0, 0, 0}, sb1 = {1, 0.01, 0, 0, 0, 0, 0, 0, 0};
  const Eigen::Quaterniond qe = expQ(Eigen::Vector3d(-1.5, 0.0, -1.5));
  std::vector<double> ext = {0.0, 0.05, 0.0, qe.x(), qe.y(), qe.z(), qe.w()};
  std::vector<double> lam = {0.25};

  auto info = std::make_shared<MarginalizationInfo>();
  info->addResidualBlock(ResidualBlockInfo(new ImuFactor(&pre, Eigen::Vector3d(0, 0, 9.81)), nullptr,
                                           {pose0.data(), sb0.data(), pose1.data(), sb1.data()}, {0, 1}));
  ceres::CauchyLoss cauchy(1.0);
  info->addResidualBlock(ResidualBlockInfo(
      new MonoReprojectionFactor(Eigen::Vector3d(0.1, 0.05, 1.0), Eigen::Vector3d(0.12, 0.04, 1.0), 300.0), &cauchy,
      {pose0.data(), pose1.data(), ext.data(), lam.data()}, {0, 3}));
  info->preMarginalize();
  info->marginalize();
  ASSERT_TRUE(info->valid);
  EXPECT_EQ(info->m, 6 + 9 + 1);
  EXPECT_EQ(info->n, 6 + 9 + 6);  // pose1, sb1, ext in their tangent sizes
  MarginalizationFactor prior(info);
  ASSERT_EQ(prior.parameter_block_sizes(), (std::vector<int32_t>{7, 9, 7}));
  EXPECT_EQ(prior.num_residuals(), 21);

  const PoseManifold manifold;
  std::vector<std::vector<double>> x = {pose1, sb1, ext};
  for (int k = 0; k < 9; ++k) x[1][k] += 0.05 * n(rng);
  double d[6] = {0.01, -0.02, 0.03, 0.05, -0.04, 0.02};
  manifold.Plus(pose1.data(), d, x[0].data());
  for (bool flip : {false, true}) {
    if (flip) for (int k = 3; k < 7; ++k) x[2][k] = -x[2][k];  // same rotation, other sign
    std::vector<double*> ptrs = {x[0].data(), x[1].data(), x[2].data()};
    std::vector<RowMat> J = {RowMat(21, 7), RowMat(21, 9), RowMat(21, 7)};
    double* jp[3] = {J[0].data(), J[1].data(), J[2].data()};
    Eigen::VectorXd r(21);
    ASSERT_TRUE(prior.Evaluate(ptrs.data(), r.data(), jp));
    EXPECT_LT(vins_test::maxRelativeJacobianError(prior, x), 1e-6) << "flip " << flip;
    if (flip) {  // the residual does not see the sign
      for (int k = 3; k < 7; ++k) x[2][k] = -x[2][k];
      Eigen::VectorXd r2(21);
      std::vector<double*> p2 = {x[0].data(), x[1].data(), x[2].data()};
      ASSERT_TRUE(prior.Evaluate(p2.data(), r2.data(), nullptr));
      EXPECT_LT((r - r2).norm(), 1e-12);
    }
  }
}

// Absolute prior on a pose block (fixes the gauge of the nonlinear test): r = 10 [p - p_ref; 2 vec(q_ref^-1 q)].
struct PosePrior {
  Eigen::Vector3d p_ref;
  Eigen::Quaterniond q_ref;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    const Eigen::Quaternion<T> q(x[6], x[3], x[4], x[5]);
    const Eigen::Quaternion<T> e = q_ref.conjugate().cast<T>() * q;
    for (int k = 0; k < 3; ++k) {
      r[k] = T(10.0) * (x[k] - T(p_ref[k]));
      r[3 + k] = T(20.0) * e.vec()[k];
    }
    return true;
  }
  static ceres::CostFunction* Create(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
    return new ceres::AutoDiffCostFunction<PosePrior, 6, 7>(new PosePrior{p, q});
  }
};

// Nonlinear check of the prior: for a small move of the kept blocks, minimizing the full cost over the
// dropped blocks changes the cost like the prior does, up to third order.
TEST(Marginalization, PriorMatchesEliminatedCostToSecondOrder) {
  // Twelve landmarks anchored in pose0 (dropped with it) and seen again from pose1 (kept). Exact
  // observations: at this linearization point every residual is zero and the dropped blocks are optimal, so
  // the Gauss-Newton prior must match the eliminated cost up to third order in the move of pose1.
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  const Eigen::Quaterniond qa = expQ(Eigen::Vector3d(0.05, 0.1, 0.0)), qb = expQ(Eigen::Vector3d(0.0, 0.12, 0.02));
  const Eigen::Vector3d pa(0, 0, 0), pb(0.3, 0.0, 0.05);
  std::vector<double> pose0 = {pa.x(), pa.y(), pa.z(), qa.x(), qa.y(), qa.z(), qa.w()};
  std::vector<double> pose1 = {pb.x(), pb.y(), pb.z(), qb.x(), qb.y(), qb.z(), qb.w()};
  std::vector<double> ext = {0, 0, 0, 0, 0, 0, 1};
  std::vector<std::vector<double>> lams;
  std::vector<Eigen::Vector3d> obs_i, obs_j;
  for (int k = 0; k < 12; ++k) {
    obs_i.emplace_back(u(rng), u(rng), 1.0);
    const double depth = 2.0 + 10.0 * (u(rng) + 0.3);
    lams.push_back({1.0 / depth});
    const Eigen::Vector3d pw = qa * (obs_i.back() * depth) + pa;
    const Eigen::Vector3d pc = qb.inverse() * (pw - pb);
    obs_j.push_back(pc / pc.z());
  }
  auto make = [&](size_t k) { return new MonoReprojectionFactor(obs_i[k], obs_j[k], 1.0); };
  auto info = std::make_shared<MarginalizationInfo>();
  for (size_t k = 0; k < lams.size(); ++k)
    info->addResidualBlock(ResidualBlockInfo(make(k), nullptr, {pose0.data(), pose1.data(), ext.data(), lams[k].data()},
                                             {0, 3}));
  const Eigen::Vector3d p_ref = pa;
  const Eigen::Quaterniond q_ref = qa;
  info->addResidualBlock(ResidualBlockInfo(PosePrior::Create(p_ref, q_ref), nullptr, {pose0.data()}, {0}));
  info->preMarginalize();
  info->marginalize();
  ASSERT_TRUE(info->valid);
  MarginalizationFactor prior(info);

  // Full cost minimized over the dropped blocks (pose0, landmarks) with pose1 fixed at x.
  auto eliminated = [&](const std::vector<double>& p1) {
    std::vector<double> q0 = pose0, q1 = p1, e = ext;
    std::vector<std::vector<double>> l = lams;
    ceres::Problem problem;
    for (size_t k = 0; k < l.size(); ++k)
      problem.AddResidualBlock(make(k), nullptr, q0.data(), q1.data(), e.data(), l[k].data());
    problem.AddResidualBlock(PosePrior::Create(p_ref, q_ref), nullptr, q0.data());
    problem.SetManifold(q0.data(), makePoseManifold());
    problem.SetParameterBlockConstant(q1.data());
    problem.SetParameterBlockConstant(e.data());
    ceres::Solver::Summary summary;
    const ceres::Solver::Options opts = exactOptions(50);
    ceres::Solve(opts, &problem, &summary);
    return summary.final_cost;
  };
  auto prior_cost = [&](const std::vector<double>& p1) {
    const double* ptrs[2] = {p1.data(), ext.data()};
    Eigen::VectorXd r(prior.num_residuals());
    prior.Evaluate(ptrs, r.data(), nullptr);
    return 0.5 * r.squaredNorm();
  };
  const PoseManifold manifold;
  const double base_full = eliminated(pose1), base_prior = prior_cost(pose1);
  double prev = 0.0;
  EXPECT_LT(base_full, 1e-20);
  EXPECT_LT(base_prior, 1e-20);
  for (double s : {0.02, 0.01}) {
    const double d[6] = {s, -0.5 * s, 0.3 * s, 0.4 * s, 0.2 * s, -0.3 * s};
    std::vector<double> p1(7);
    manifold.Plus(pose1.data(), d, p1.data());
    const double dfull = eliminated(p1) - base_full, dprior = prior_cost(p1) - base_prior;
    const double err = std::abs(dfull - dprior);
    std::printf("step %.3f: cost change full %.4e prior %.4e, difference %.2e\n", s, dfull, dprior, err);
    EXPECT_LT(err, 0.05 * std::abs(dfull));
    if (prev > 0) {
      EXPECT_GT(prev / err, 4.0);  // third order: ~8x
    }
    prev = err;
  }
}

// A block the solver holds constant (a fixed extrinsic) stays out of the prior, and the prior still reproduces
// the full solution of the problem with that block held at its value.
TEST(Marginalization, ConstantBlockStaysOutOfThePriorAndKeepsTheSolution) {
  const LinearProblem lp(11);  // a(3), b(2), c(3), d(1); drop a, hold c constant
  const std::vector<double> c_value = {-0.2, 0.7, 1.1};
  std::vector<std::vector<double>> full = {{0, 0, 0}, {0, 0}, c_value, {0}};
  {
    ceres::Problem problem;
    for (size_t f = 0; f < lp.touches.size(); ++f) {
      std::vector<double*> blocks;
      for (int b : lp.touches[f]) blocks.push_back(full[b].data());
      problem.AddResidualBlock(lp.cost(f), nullptr, blocks);
    }
    problem.SetParameterBlockConstant(full[2].data());
    solve(problem);
  }
  std::vector<std::vector<double>> x = {{0.3, -1.0, 2.0}, {0.5, 0.1}, c_value, {0.9}};
  auto info = std::make_shared<MarginalizationInfo>();
  info->setConstantBlock(x[2].data());
  const std::vector<size_t> rest = addFactorsDroppingBlockA(lp, x, info.get());
  info->preMarginalize();
  info->marginalize();
  ASSERT_TRUE(info->valid);
  EXPECT_EQ(info->m, 3);
  EXPECT_EQ(info->n, 2);  // only b: c is constant
  std::unordered_map<long, double*> shift;
  for (auto& b : x) shift[reinterpret_cast<long>(b.data())] = b.data();
  const std::vector<double*> kept = info->getParameterBlocks(shift);
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_EQ(kept[0], x[1].data());
  ceres::Problem problem;
  problem.AddResidualBlock(new MarginalizationFactor(info), nullptr, kept);
  for (size_t f : rest) {
    std::vector<double*> blocks;
    for (int b : lp.touches[f]) blocks.push_back(x[b].data());
    problem.AddResidualBlock(lp.cost(f), nullptr, blocks);
  }
  problem.SetParameterBlockConstant(x[2].data());
  solve(problem);
  for (int b : {1, 3})
    for (size_t i = 0; i < x[b].size(); ++i) EXPECT_NEAR(x[b][i], full[b][i], 1e-6) << "block " << b;
  // A constant block cannot be dropped.
  MarginalizationInfo bad;
  bad.setConstantBlock(x[0].data());
  bad.addResidualBlock(ResidualBlockInfo(lp.cost(0), nullptr, {x[0].data()}, {0}));
  EXPECT_THROW(bad.preMarginalize(), std::invalid_argument);
}

TEST(Marginalization, BadUseIsRefusedWithAMessage) {
  std::vector<double> a = {1.0, 2.0};
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(2, 2);
  EXPECT_THROW(ResidualBlockInfo(new LinearCost({A}, Eigen::Vector2d::Zero()), nullptr, {a.data()}, {3}),
               std::invalid_argument);
  EXPECT_THROW(ResidualBlockInfo(new LinearCost({A}, Eigen::Vector2d::Zero()), nullptr, {a.data(), a.data()}, {0}),
               std::invalid_argument);
  MarginalizationInfo nothing;
  nothing.addResidualBlock(ResidualBlockInfo(new LinearCost({A}, Eigen::Vector2d::Zero()), nullptr, {a.data()}, {}));
  EXPECT_THROW(nothing.marginalize(), std::runtime_error);  // preMarginalize not called
  nothing.preMarginalize();
  EXPECT_THROW(nothing.marginalize(), std::runtime_error);  // nothing to drop
  std::vector<double> b = {0.0, 0.0};
  MarginalizationInfo info;
  info.addResidualBlock(ResidualBlockInfo(new LinearCost({A, A}, Eigen::Vector2d::Ones()), nullptr,
                                          {a.data(), b.data()}, {0}));
  info.preMarginalize();
  info.marginalize();
  std::unordered_map<long, double*> empty;
  EXPECT_THROW(info.getParameterBlocks(empty), std::out_of_range);
}

}  // namespace
}  // namespace vins_estimator

namespace vins_estimator {
namespace {
// A window-like marginalization: pose0 and sb0 dropped with 25 depths anchored in pose0 (stereo pairs to pose1
// and pose2 under a Cauchy loss, noisy so that the loss' second-order correction acts), the speed-biases chained
// by 15-row linear factors, fixed extrinsics; then pose1 and sb1 dropped from the resulting prior (the prior
// factor's path) together with more depths. `window`: MarginalizationInfo::setUseWindowSystem.
std::vector<std::shared_ptr<MarginalizationInfo>> windowMarginalizations(bool window) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  static std::vector<std::vector<double>> poses, sbs, depths;
  static std::vector<double> ext0, ext1;
  ext0 = {0, 0, 0, 0, 0, 0, 1};
  ext1 = {0.11, 0, 0, 0, 0, 0, 1};
  poses.clear();
  sbs.clear();
  depths.clear();
  for (int k = 0; k < 3; ++k) {
    const Eigen::Quaterniond q = expQ(Eigen::Vector3d(0.05 * k, 0.1 - 0.03 * k, 0.02));
    poses.push_back({0.3 * k, 0.05 * k, 0.02 * k, q.x(), q.y(), q.z(), q.w()});
    sbs.push_back(std::vector<double>(9));
    for (double& v : sbs.back()) v = 0.1 * n(rng);
  }
  std::vector<std::shared_ptr<MarginalizationInfo>> out;
  auto info = std::make_shared<MarginalizationInfo>();
  info->setUseWindowSystem(window);
  info->setConstantBlock(ext0.data());
  info->setConstantBlock(ext1.data());
  static ceres::CauchyLoss loss(1.0);
  auto addDepths = [&](MarginalizationInfo* mi, int anchor) {
    for (int l = 0; l < 25; ++l) {
      depths.push_back({1.0 / (2.0 + 8.0 * (u(rng) + 0.4))});
    }
    for (size_t l = depths.size() - 25; l < depths.size(); ++l) {
      const Eigen::Vector3d pi(u(rng), u(rng), 1.0);
      for (int j = anchor + 1; j < 3; ++j) {
        // 2-5 px of noise at a focal of 460: most blocks in the Cauchy loss' curved part.
        const Eigen::Vector3d lj(u(rng), u(rng), 1.0), rj = lj + Eigen::Vector3d(-0.02, 0.004 * n(rng), 0);
        mi->addResidualBlock(ResidualBlockInfo(new StereoPairFactor(pi, lj, rj, 460.0 / 1.5), &loss,
                                               {poses[anchor].data(), poses[j].data(), ext0.data(), ext1.data(),
                                                depths[l].data()},
                                               {0, 4}));
      }
    }
  };
  auto addChain = [&](MarginalizationInfo* mi, int k) {  // pose k, sb k -> pose k+1, sb k+1
    std::vector<Eigen::MatrixXd> A;
    for (int c : {7, 9, 7, 9}) A.push_back(Eigen::MatrixXd::Random(15, c));
    Eigen::VectorXd z = Eigen::VectorXd::Random(15);
    mi->addResidualBlock(ResidualBlockInfo(new LinearCost(A, z), nullptr,
                                           {poses[k].data(), sbs[k].data(), poses[k + 1].data(), sbs[k + 1].data()},
                                           {0, 1}));
  };
  std::srand(9);
  addDepths(info.get(), 0);
  addChain(info.get(), 0);
  info->preMarginalize();
  info->marginalize();
  out.push_back(info);
  std::unordered_map<long, double*> shift;
  for (auto* v : {&poses[1], &poses[2], &sbs[1], &sbs[2]}) shift[reinterpret_cast<long>(v->data())] = v->data();
  const std::vector<double*> kept = info->getParameterBlocks(shift);
  auto second = std::make_shared<MarginalizationInfo>();
  second->setUseWindowSystem(window);
  second->setConstantBlock(ext0.data());
  second->setConstantBlock(ext1.data());
  std::vector<int> drop;
  for (size_t b = 0; b < kept.size(); ++b)
    if (kept[b] == poses[1].data() || kept[b] == sbs[1].data()) drop.push_back(static_cast<int>(b));
  poses[2][0] += 0.01;  // the prior evaluated away from its linearization point: D is not the identity
  poses[1][4] += 0.002;
  second->addResidualBlock(ResidualBlockInfo(new MarginalizationFactor(info), nullptr, kept, drop));
  addDepths(second.get(), 1);
  addChain(second.get(), 1);
  second->preMarginalize();
  second->marginalize();
  out.push_back(second);
  return out;
}
}  // namespace

// The window solver's system (ba_solver: schur) gives the dense path's prior: J^T J and J^T r of the prior
// within 1e-9 (relative), over a first and a chained marginalization.
TEST(Marginalization, WindowSystemGivesTheDensePrior) {
  const auto dense = windowMarginalizations(false);
  const auto window = windowMarginalizations(true);
  for (size_t k = 0; k < dense.size(); ++k) {
    ASSERT_TRUE(dense[k]->valid && window[k]->valid);
    ASSERT_EQ(dense[k]->n, window[k]->n);
    ASSERT_EQ(dense[k]->m, window[k]->m);
    const Eigen::MatrixXd& Hd = dense[k]->information();
    const Eigen::MatrixXd& Hw = window[k]->information();
    const Eigen::VectorXd gd = dense[k]->linearized_jacobians.transpose() * dense[k]->linearized_residuals;
    const Eigen::VectorXd gw = window[k]->linearized_jacobians.transpose() * window[k]->linearized_residuals;
    const double dH = (Hd - Hw).norm() / Hd.norm(), dg = (gd - gw).norm() / gd.norm();
    std::printf("marginalization %zu (m %d, n %d): |dH|/|H| %.2e, |dg|/|g| %.2e\n", k, dense[k]->m, dense[k]->n, dH,
                dg);
    EXPECT_LT(dH, 1e-9);
    EXPECT_LT(dg, 1e-9);
  }
}


namespace {
// A window of four frames for the marginalization from the solve: poses (PoseManifold) and speed-biases chained by
// 15-row linear factors, a linear prior-like factor on frame 0, stereo pairs under a Cauchy loss of 30 landmarks
// anchored in frame 0 and of 30 anchored in frame 1 (fixed extrinsics, constant blocks), each seen by the later
// frames. Built into a ResidualList (as the local BA's) and, for the reference, the blocks that touch frame 0 or
// its landmarks into a MarginalizationInfo with their drop sets (WindowPrior::marginalizeOldest's way).
struct SolvedWindow {
  std::vector<std::vector<double>> poses, sbs, depths;
  std::vector<double> ext0{0, 0, 0, 0, 0, 0, 1}, ext1{0.11, 0, 0, 0, 0, 0, 1};
  std::vector<std::unique_ptr<ceres::CostFunction>> costs;
  ceres::CauchyLoss loss{1.0};
  PoseManifold manifold;
  ResidualList list;
  std::vector<double*> eliminate;
  std::shared_ptr<MarginalizationInfo> reference = std::make_shared<MarginalizationInfo>();

  SolvedWindow() {
    std::mt19937 rng(11);
    std::normal_distribution<double> n(0.0, 1.0);
    std::uniform_real_distribution<double> u(-0.4, 0.4);
    for (int k = 0; k < 4; ++k) {
      const Eigen::Quaterniond q = expQ(Eigen::Vector3d(0.05 * k, 0.1 - 0.03 * k, 0.02));
      poses.push_back({0.3 * k, 0.05 * k, 0.02 * k, q.x(), q.y(), q.z(), q.w()});
      sbs.push_back(std::vector<double>(9));
      for (double& v : sbs.back()) v = 0.1 * n(rng);
    }
    depths.assign(60, std::vector<double>(1));
    for (auto& d : depths) d[0] = 1.0 / (2.0 + 8.0 * (u(rng) + 0.4));
    reference->setUseWindowSystem(true);
    reference->setConstantBlock(ext0.data());
    reference->setConstantBlock(ext1.data());
    list.constant = {ext0.data(), ext1.data()};
    for (auto& p : poses) list.manifolds.emplace(p.data(), &manifold);
    std::srand(13);
    auto linear = [&](std::vector<double*> blocks, bool drops) {
      std::vector<Eigen::MatrixXd> A;
      for (double* b : blocks) A.push_back(Eigen::MatrixXd::Random(15, b == poses[0].data() || b == poses[1].data() ||
                                                                           b == poses[2].data() || b == poses[3].data()
                                                                       ? 7 : 9));
      add(new LinearCost(A, Eigen::VectorXd::Random(15)), nullptr, blocks, drops);
    };
    linear({poses[0].data(), sbs[0].data()}, true);  // stands in for the prior r_M
    for (int k = 0; k < 3; ++k)
      linear({poses[k].data(), sbs[k].data(), poses[k + 1].data(), sbs[k + 1].data()}, k == 0);
    for (int l = 0; l < 60; ++l) {
      const int anchor = l < 30 ? 0 : 1;
      eliminate.push_back(depths[l].data());
      const Eigen::Vector3d pi(u(rng), u(rng), 1.0);
      for (int j = anchor + 1; j < 4; ++j) {
        // 2-5 px of noise at a focal of 460: most blocks in the Cauchy loss' curved part.
        const Eigen::Vector3d lj(u(rng), u(rng), 1.0), rj = lj + Eigen::Vector3d(-0.02, 0.004 * n(rng), 0);
        add(new StereoPairFactor(pi, lj, rj, 460.0 / 1.5), &loss,
            {poses[anchor].data(), poses[j].data(), ext0.data(), ext1.data(), depths[l].data()}, anchor == 0);
      }
    }
    reference->preMarginalize();
    reference->marginalize();
  }
  // Into the list; into the reference if it touches frame 0 (drop set: pose 0, sb 0 and the depth).
  void add(ceres::CostFunction* cost, ceres::LossFunction* l, const std::vector<double*>& blocks, bool marginalized) {
    costs.emplace_back(cost);
    list.items.push_back({cost, l, static_cast<int>(list.params.size()), static_cast<int>(blocks.size())});
    list.params.insert(list.params.end(), blocks.begin(), blocks.end());
    if (!marginalized) return;
    std::vector<int> drop;
    for (size_t b = 0; b < blocks.size(); ++b)
      if (blocks[b] == poses[0].data() || blocks[b] == sbs[0].data() || (blocks.size() == 5 && b == 4))
        drop.push_back(static_cast<int>(b));
    reference->addResidualBlock(ResidualBlockInfo(
        std::shared_ptr<ceres::CostFunction>(std::shared_ptr<void>(), cost), l, blocks, drop));
  }
};

// J^T J and J^T r of a prior in the tangent order of `blocks` (each kept block's columns moved there).
void priorSystem(const MarginalizationInfo& info, const std::vector<double*>& blocks, Eigen::MatrixXd* H,
                 Eigen::VectorXd* g) {
  std::vector<int> cols;
  for (double* b : blocks) {
    const auto it = std::find(info.keep_block_addr.begin(), info.keep_block_addr.end(), b);
    ASSERT_NE(it, info.keep_block_addr.end());
    const size_t i = it - info.keep_block_addr.begin();
    for (int k = 0; k < MarginalizationInfo::localSize(info.keep_block_size[i]); ++k)
      cols.push_back(info.keep_block_idx[i] - info.m + k);
  }
  ASSERT_EQ(static_cast<int>(cols.size()), info.n);
  const Eigen::MatrixXd& A = info.information();
  const Eigen::VectorXd b = info.linearized_jacobians.transpose() * info.linearized_residuals;
  H->resize(info.n, info.n);
  g->resize(info.n);
  for (int i = 0; i < info.n; ++i) {
    (*g)(i) = b(cols[i]);
    for (int j = 0; j < info.n; ++j) (*H)(i, j) = A(cols[i], cols[j]);
  }
}
}  // namespace

// The prior from the solve's own system (WindowSystem::setMarginalized, MarginalizationInfo::marginalizeSolved)
// equals the prior of the blocks that touch frame 0 linearized on their own: J^T J and J^T r within 1e-9
// (relative); the landmarks anchored in frame 1 stay out, and the solve's H is the sum of both parts.
TEST(Marginalization, SolvedSystemGivesThePriorOfTheBlocksThatTouchTheDroppedFrame) {
  SolvedWindow win;
  WindowSystem sys;
  sys.setup(win.list, win.eliminate, {});
  Eigen::VectorXd x;
  sys.readState(&x);
  double cost_plain = 0.0, cost_split = 0.0;
  ASSERT_TRUE(sys.evaluate(x, true, &cost_plain));
  const Eigen::VectorXd g_plain = sys.gradient(), d_plain = sys.diagonal();
  sys.setMarginalized({win.poses[0].data(), win.sbs[0].data()});
  ASSERT_TRUE(sys.marginalizing());
  ASSERT_TRUE(sys.evaluate(x, true, &cost_split));
  EXPECT_NEAR(cost_split, cost_plain, 1e-12 * cost_plain);
  EXPECT_LT((sys.gradient() - g_plain).norm(), 1e-12 * g_plain.norm());
  EXPECT_LT((sys.diagonal() - d_plain).norm(), 1e-12 * d_plain.norm());

  MarginalizationInfo solved;
  solved.marginalizeSolved(sys);
  ASSERT_TRUE(solved.valid && win.reference->valid);
  ASSERT_EQ(solved.n, win.reference->n);
  ASSERT_EQ(solved.m, win.reference->m - 30);  // the reference counts its 30 depths in m
  // Kept: what the IMU factor 0 -> 1 and frame 0's landmarks reach; sb 2 and sb 3 only the rest does.
  const std::vector<double*> kept{win.poses[1].data(), win.sbs[1].data(), win.poses[2].data(), win.poses[3].data()};
  const std::vector<int> kept_size{7, 9, 7, 7};
  Eigen::MatrixXd Hs, Hr;
  Eigen::VectorXd gs, gr;
  priorSystem(solved, kept, &Hs, &gs);
  priorSystem(*win.reference, kept, &Hr, &gr);
  const double dH = (Hs - Hr).norm() / Hr.norm(), dg = (gs - gr).norm() / gr.norm();
  std::printf("solved prior (m %d, n %d) against the re-linearized one: |dH|/|H| %.2e, |dg|/|g| %.2e\n", solved.m,
              solved.n, dH, dg);
  EXPECT_LT(dH, 1e-9);
  EXPECT_LT(dg, 1e-9);
  for (size_t i = 0; i < kept.size(); ++i)  // the linearization point: the blocks' values
    EXPECT_EQ(solved.keep_block_data[std::find(solved.keep_block_addr.begin(), solved.keep_block_addr.end(),
                                               kept[i]) - solved.keep_block_addr.begin()],
              Eigen::Map<const Eigen::VectorXd>(kept[i], kept_size[i]));

  sys.setMarginalized({});
  EXPECT_FALSE(sys.marginalizing());
  EXPECT_THROW(sys.marginalSystem(1e-8, &Hs, &gs, nullptr, nullptr), std::logic_error);
}

// moveGauge: the prior moved with the states (yaw about z and a translation, as the gauge anchor moves the window)
// has the residual it had before the move, to 1e-10, at states away from its linearization point.
TEST(Marginalization, PriorMovedWithTheGaugeKeepsItsResidual) {
  SolvedWindow win;
  auto prior = win.reference;
  std::vector<double*> blocks = prior->keep_block_addr;
  std::vector<std::vector<double>> states;
  std::mt19937 rng(17);
  std::normal_distribution<double> n(0.0, 0.02);
  for (size_t i = 0; i < blocks.size(); ++i) {
    states.emplace_back(blocks[i], blocks[i] + prior->keep_block_size[i]);
    if (prior->keep_block_size[i] == 7) {
      for (int k = 0; k < 3; ++k) states.back()[k] += n(rng);
      Eigen::Map<Eigen::Quaterniond> q(states.back().data() + 3);
      q = (expQ(Eigen::Vector3d(n(rng), n(rng), n(rng))) * q).normalized();
    } else {
      for (double& v : states.back()) v += n(rng);
    }
  }
  auto residual = [&](const std::shared_ptr<MarginalizationInfo>& info) {
    std::vector<const double*> ptrs;
    for (auto& st : states) ptrs.push_back(st.data());
    Eigen::VectorXd r(info->n);
    MarginalizationFactor(info).Evaluate(ptrs.data(), r.data(), nullptr);
    return r;
  };
  const Eigen::VectorXd before = residual(prior);
  const Eigen::Matrix3d dR = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d p_from(0.2, -0.1, 0.05), p_to(1.0, 2.0, -0.5);
  std::vector<const double*> poses, speed_biases;
  for (size_t i = 0; i < blocks.size(); ++i) {
    std::vector<double>& st = states[i];
    if (prior->keep_block_size[i] == 7) {
      poses.push_back(blocks[i]);
      Eigen::Map<Eigen::Vector3d> p(st.data());
      Eigen::Map<Eigen::Quaterniond> q(st.data() + 3);
      p = dR * (p - p_from) + p_to;
      q = Eigen::Quaterniond(dR * q.toRotationMatrix()).normalized();
    } else {
      speed_biases.push_back(blocks[i]);
      Eigen::Map<Eigen::Vector3d> v(st.data());
      v = dR * v;
    }
  }
  const auto unmoved = std::make_shared<MarginalizationInfo>(*prior);
  prior->moveGauge(dR, p_from, p_to, poses, speed_biases);
  const Eigen::VectorXd after = residual(prior);
  std::printf("prior residual before / after the move: |r| %.4f / %.4f, |dr| %.2e\n", before.norm(), after.norm(),
              (after - before).norm());
  EXPECT_GT(before.norm(), 1e-3);
  EXPECT_LT((after - before).norm(), 1e-10 * before.norm() + 1e-12);
  // The prior left where it was sees the move as a displacement of the states.
  EXPECT_GT((residual(unmoved) - before).norm(), 0.1 * before.norm());
}

}  // namespace vins_estimator

