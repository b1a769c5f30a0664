// The hand-written window solver (estimator.ba_solver: schur) against Ceres, the reference: the estimator run on
// the same synthetic flight with either solver gives the same trajectory to 1e-6 m (every local BA takes the same
// steps), with fixed and with estimated extrinsics and td, Dogleg and Levenberg-Marquardt; and the reduced camera
// system's solve equals the dense solve of the full system.
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <vector>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "sim_helpers.h"
#include "vins_estimator/estimator.h"
#include "vins_estimator/factors/pose_manifold.h"
#include "vins_estimator/window_system.h"

using namespace vins_estimator;

namespace {

const std::string kConfig = std::string(VINS_SOURCE_DIR) + "/config/euroc/euroc_stereo_imu.yaml";

struct Run {
  std::vector<Eigen::Vector3d> est, gt;
  std::vector<Eigen::Quaterniond> q;
  int solves = 0, iterations = 0, keyframes = 0, solved_marginalizations = 0, resets = 0;
};

// The flight of these tests: 20 s of the simulator's default trajectory, frames at 10 Hz.
vins_sim::SimOptions flightOptions() {
  vins_sim::SimOptions so;
  so.duration_s = 20.0;
  so.cam_rate_hz = 10.0;
  return so;
}

Run runFlight(EstimatorConfig c, const vins_sim::SimOptions& so, const vins_sim::SimData& d) {
  c.reprojection_sigma_px = so.pixel_noise;
  c.max_solver_time = 2.0;  // the iteration limit binds, not the machine's load
  c.calib = vins_sim::simCalib();
  c.imu = vins_sim::imuNoise(so);
  Estimator e(c);
  Run r;
  int64_t prev = std::numeric_limits<int64_t>::min();
  for (size_t f = 0; f < d.frames.size(); ++f) {
    const EstimatorStatus s = e.processFrame(d.frames[f], vins_sim::imuBetween(d.imu, prev, d.frames[f].stamp_ns));
    prev = d.frames[f].stamp_ns;
    if (e.lastTiming().local_ba_ms > 0) {
      ++r.solves;
      r.iterations += e.lastTiming().ba_iterations;
      r.keyframes += e.lastTiming().keyframe;
    }
    if (s != EstimatorStatus::kTracking) continue;
    r.est.push_back(e.latestState().p);
    r.q.push_back(e.latestState().q);
    r.gt.push_back(d.truth[f].p);
  }
  r.solved_marginalizations = e.solvedMarginalizations();
  r.resets = e.resetCount();
  return r;
}

// Both solvers on one 20 s flight: the same number of iterations, the trajectories within `tol` [m, rad].
void expectSameTrajectory(EstimatorConfig c, const char* what, double tol = 1e-6) {
  const vins_sim::SimOptions so = flightOptions();
  const auto d = vins_sim::simulate(vins_sim::Trajectory(), so);
  c.ba_solver = BaSolver::kCeres;
  const Run ref = runFlight(c, so, d);
  c.ba_solver = BaSolver::kSchur;
  c.marginalize_from_solve = false;  // the solvers alone: both priors linearized after the solve
  const Run sch = runFlight(c, so, d);
  ASSERT_EQ(ref.est.size(), sch.est.size()) << what;
  ASSERT_GT(ref.est.size(), d.frames.size() * 9 / 10) << what << ": tracked too few frames";
  double dp = 0.0, dq = 0.0;
  for (size_t i = 0; i < ref.est.size(); ++i) {
    dp = std::max(dp, (ref.est[i] - sch.est[i]).norm());
    dq = std::max(dq, ref.q[i].angularDistance(sch.q[i]));
  }
  const double ate_ref = vins_sim::alignPosYaw(ref.est, ref.gt).rmse, ate_sch = vins_sim::alignPosYaw(sch.est, sch.gt).rmse;
  std::printf("%s: %zu frames, %d solves, iterations %d (ceres) / %d (schur), max |dp| %.2e m, max |dq| %.2e rad, "
              "ATE posyaw %.5f / %.5f m\n", what, ref.est.size(), ref.solves, ref.iterations, sch.iterations, dp, dq,
              ate_ref, ate_sch);
  EXPECT_EQ(ref.solves, sch.solves) << what;
  EXPECT_EQ(ref.iterations, sch.iterations) << what << ": the solvers took different steps";
  EXPECT_LT(dp, tol) << what;
  EXPECT_LT(dq, tol) << what;
  EXPECT_LT(std::abs(ate_sch - ate_ref), 0.01 * ate_ref) << what;
}

}  // namespace

// The plain window (extrinsics and td held; the shipped config estimates td, the last test covers that).
static EstimatorConfig plainWindow() {
  EstimatorConfig c = EstimatorConfig::load(kConfig);
  c.estimate_extrinsic = false;
  c.estimate_td = false;
  return c;
}

TEST(WindowSolver, SameTrajectoryAsCeresWithDogleg) {
  expectSameTrajectory(plainWindow(), "dogleg, fixed extrinsics and td");
}

TEST(WindowSolver, SameTrajectoryAsCeresWithLevenbergMarquardt) {
  EstimatorConfig c = plainWindow();
  c.trust_region = TrustRegion::kLevenbergMarquardt;
  expectSameTrajectory(c, "levenberg_marquardt");
}

// Extrinsics and td as camera-side blocks of the reduced system (shared by every landmark's residuals). The first
// solve with a prior frees the extrinsics. Before the extrinsic prior (extrinsic_prior_factor.h) that prior did not
// constrain them, and the system was so ill-conditioned that rounding alone kept the solvers 8e-6 m apart; with it,
// 2e-8 m (measured). Same steps (iterations) and ATE, trajectories within 0.1 mm.
TEST(WindowSolver, SameStepsAsCeresWithExtrinsicsAndTd) {
  EstimatorConfig c = EstimatorConfig::load(kConfig);
  c.estimate_extrinsic = true;
  c.estimate_td = true;
  expectSameTrajectory(c, "dogleg, extrinsics and td estimated", 1e-4);
}

// The keyframe prior from the local BA's own last linearization (marginalize_from_solve) against the prior
// linearized once more after the solve, gauge anchor and outlier removal: the same flight tracked, every keyframe
// of a full window but the first takes the solved prior, and the ATE is no worse (at most 1.25x; measured 5.6 mm
// against 9.0 mm). The two priors differ (the old prior's residual at the anchored states, the outliers removed
// after the solve, the td velocities of the solve's start), and the closed loop carries that: the trajectories
// move apart by up to 13 mm (measured), bounded here at 3 cm and 10 mrad.
TEST(WindowSolver, PriorFromTheSolveTracksAsTheRelinearizedPrior) {
  const vins_sim::SimOptions so = flightOptions();
  const auto d = vins_sim::simulate(vins_sim::Trajectory(), so);
  EstimatorConfig c = EstimatorConfig::load(kConfig);
  ASSERT_EQ(c.ba_solver, BaSolver::kSchur);
  ASSERT_TRUE(c.marginalize_from_solve);
  const ::Run solved = runFlight(c, so, d);
  c.marginalize_from_solve = false;
  const ::Run again = runFlight(c, so, d);
  ASSERT_EQ(solved.est.size(), again.est.size());
  ASSERT_GT(solved.est.size(), d.frames.size() * 9 / 10) << "tracked too few frames";
  double dp = 0.0, dq = 0.0;
  for (size_t i = 0; i < solved.est.size(); ++i) {
    dp = std::max(dp, (solved.est[i] - again.est[i]).norm());
    dq = std::max(dq, solved.q[i].angularDistance(again.q[i]));
  }
  const double ate_solved = vins_sim::alignPosYaw(solved.est, solved.gt).rmse;
  const double ate_again = vins_sim::alignPosYaw(again.est, again.gt).rmse;
  std::printf("prior from the solve: %d of %d keyframe updates, max |dp| %.2e m, max |dq| %.2e rad, ATE posyaw "
              "%.5f (solved) / %.5f (re-linearized) m\n", solved.solved_marginalizations, solved.keyframes, dp, dq,
              ate_solved, ate_again);
  EXPECT_EQ(again.solved_marginalizations, 0);
  // Keyframes before the window is full, and the first one with a prior, slide nothing or take the other path.
  EXPECT_GE(solved.solved_marginalizations, solved.keyframes - c.window_size - 2);
  EXPECT_LT(dp, 0.03);
  EXPECT_LT(dq, 0.01);
  EXPECT_LT(ate_solved, 1.25 * ate_again);
  EXPECT_LT(ate_solved, 0.02);
}

// Under the full-pose gauge anchor the move after each solve turns roll and pitch as well, which the IMU factors are
// not invariant to: a prior from the solve, moved with the window, would no longer fit it (rendered V1_01 with the
// real IMU: 17-18 resets in 30 s). That anchor keeps the prior linearized after the move, and tracks.
TEST(WindowSolver, FullPoseAnchorLinearizesThePriorAfterTheMove) {
  const vins_sim::SimOptions so = flightOptions();
  const auto d = vins_sim::simulate(vins_sim::Trajectory(), so);
  EstimatorConfig c = EstimatorConfig::load(kConfig);
  ASSERT_TRUE(c.marginalize_from_solve);
  c.gauge_anchor = EstimatorConfig::GaugeAnchor::kFullPose;
  const ::Run run = runFlight(c, so, d);
  const double ate = vins_sim::alignPosYaw(run.est, run.gt).rmse;
  std::printf("full-pose anchor: %d of %d keyframe updates from the solve, %d resets, ATE posyaw %.5f m\n",
              run.solved_marginalizations, run.keyframes, run.resets, ate);
  EXPECT_EQ(run.solved_marginalizations, 0);
  EXPECT_EQ(run.resets, 0);
  EXPECT_GT(run.est.size(), d.frames.size() * 9 / 10) << "tracked too few frames";
  EXPECT_LT(ate, 0.05);  // measured 0.032 m: the full-pose anchor is the worse choice (yaw_position: 0.0056 m)
}

namespace {
// r = A [x_1; ..; x_k] - z over some blocks: a linear test cost.
class LinearCost : public ceres::CostFunction {
 public:
  LinearCost(Eigen::MatrixXd A, Eigen::VectorXd z, std::vector<int> sizes) : A_(std::move(A)), z_(std::move(z)) {
    set_num_residuals(static_cast<int>(z_.size()));
    *mutable_parameter_block_sizes() = sizes;
  }
  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override {
    Eigen::Map<Eigen::VectorXd> r(residuals, z_.size());
    r = -z_;
    int col = 0;
    for (size_t k = 0; k < parameter_block_sizes().size(); ++k) {
      const int n = parameter_block_sizes()[k];
      r += A_.middleCols(col, n) * Eigen::Map<const Eigen::VectorXd>(x[k], n);
      if (jacobians && jacobians[k])
        Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(jacobians[k], z_.size(),
                                                                                           n) = A_.middleCols(col, n);
      col += n;
    }
    return true;
  }

 private:
  Eigen::MatrixXd A_;
  Eigen::VectorXd z_;
};
}  // namespace

// Three "poses" (6), two "speed-biases" (9) and 30 scalar "depths", each depth seen with one or two poses (residuals
// of 2 and 4 rows: the small path) and the poses chained by 15-row residuals (the dense path), with a Cauchy loss.
TEST(WindowSystem, ReducedSolveEqualsTheDenseSolveOfTheFullSystem) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<std::vector<double>> cams = {std::vector<double>(6), std::vector<double>(9), std::vector<double>(6),
                                           std::vector<double>(9), std::vector<double>(6)};
  std::vector<double> depths(30);
  for (auto& c : cams) for (double& v : c) v = n(rng);
  for (double& v : depths) v = n(rng);
  auto random = [&](int rows, int cols) {
    Eigen::MatrixXd m(rows, cols);
    for (int i = 0; i < m.size(); ++i) m.data()[i] = n(rng);
    return m;
  };
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  ceres::CauchyLoss cauchy(1.0);
  std::vector<double*> elim;
  for (size_t l = 0; l < depths.size(); ++l) {
    elim.push_back(&depths[l]);
    const int a = 2 * (l % 3), b = 2 * ((l + 1) % 3);  // poses are cams 0, 2, 4
    if (l % 2) {
      problem.AddResidualBlock(new LinearCost(random(4, 13), 3 * random(4, 1), {6, 6, 1}), &cauchy, cams[a].data(),
                               cams[b].data(), &depths[l]);
    } else {
      problem.AddResidualBlock(new LinearCost(random(2, 7), random(2, 1), {6, 1}), &cauchy, cams[a].data(),
                               &depths[l]);
    }
  }
  problem.AddResidualBlock(new LinearCost(random(15, 30), random(15, 1), {6, 9, 6, 9}), nullptr, cams[0].data(),
                           cams[1].data(), cams[2].data(), cams[3].data());
  problem.AddResidualBlock(new LinearCost(random(15, 21), random(15, 1), {6, 9, 6}), nullptr, cams[2].data(),
                           cams[3].data(), cams[4].data());
  problem.AddResidualBlock(new LinearCost(random(9, 9), random(9, 1), {9}), nullptr, cams[1].data());
  WindowSystem sys;
  sys.setup(problem, elim);
  ASSERT_EQ(sys.cameraSize(), 36);
  ASSERT_EQ(sys.tangentSize(), 66);
  Eigen::VectorXd x;
  sys.readState(&x);
  double cost = 0.0;
  ASSERT_TRUE(sys.evaluate(x, true, &cost));
  // The dense reference: J^T J and J^T r of the corrected full Jacobian, from Ceres' own evaluation.
  ceres::CRSMatrix crs;
  std::vector<double> residuals, gradient;
  double ceres_cost = 0.0;
  ceres::Problem::EvaluateOptions eo;
  for (int k : {0, 2, 4, 1, 3}) eo.parameter_blocks.push_back(cams[k].data());  // the poses touch depths: first
  for (double& dpt : depths) eo.parameter_blocks.push_back(&dpt);
  problem.Evaluate(eo, &ceres_cost, &residuals, &gradient, &crs);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r)
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) J(r, crs.cols[k]) = crs.values[k];
  const Eigen::VectorXd g = Eigen::Map<Eigen::VectorXd>(gradient.data(), gradient.size());
  Eigen::VectorXd reg(66);
  for (int i = 0; i < 66; ++i) reg(i) = 1e-3 * (1 + i % 5);
  Eigen::MatrixXd H = J.transpose() * J;
  H.diagonal() += reg;
  const Eigen::VectorXd y_ref = H.ldlt().solve(g);
  Eigen::VectorXd y;
  ASSERT_TRUE(sys.solve(reg, &y));
  const double err = (y - y_ref).norm() / y_ref.norm();
  const double dcost = std::abs(cost - ceres_cost) / ceres_cost, dg = (sys.gradient() - g).norm() / g.norm();
  const Eigen::VectorXd v = Eigen::VectorXd::Random(66);
  const double dquad = std::abs(sys.quadraticForm(v) - (J * v).squaredNorm()) / (J * v).squaredNorm();
  std::printf("reduced vs dense solve: relative error %.2e; cost %.2e, gradient %.2e, |Jv|^2 %.2e (relative)\n", err,
              dcost, dg, dquad);
  EXPECT_LT(err, 1e-9);
  EXPECT_LT(dcost, 1e-12);
  EXPECT_LT(dg, 1e-12);
  EXPECT_LT(dquad, 1e-12);
  // A residual on two eliminated blocks has no scalar elimination: refused.
  problem.AddResidualBlock(new LinearCost(random(2, 2), random(2, 1), {1, 1}), nullptr, &depths[0], &depths[1]);
  EXPECT_THROW(sys.setup(problem, elim), std::invalid_argument);
}
