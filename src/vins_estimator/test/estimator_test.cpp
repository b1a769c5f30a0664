// The estimator on feature-level synthetic data (ground-truth landmarks projected with 0.5 px noise, IMU with
// noise and bias random walk, no images): ATE after posyaw alignment, failure injection with reset and
// re-initialization, and bad input (duplicated / out-of-order / empty frames).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <limits>

#include "sim_helpers.h"
#include "vins_estimator/estimator.h"

using namespace vins_estimator;

namespace {

const std::string kConfig = std::string(VINS_SOURCE_DIR) + "/config/euroc/euroc_stereo_imu.yaml";

// The shared config with the simulator's calibration and noise. The pixel sigma is the simulated 0.5 px, and
// the solver time cap is lifted so that results depend on the iteration limit only, not on the machine's load.
EstimatorConfig simConfig(const vins_sim::SimOptions& so) { return vins_sim::estimatorConfig(kConfig, so); }

struct RunResult {
  std::vector<Eigen::Vector3d> est, gt;
  std::vector<int64_t> stamps;
  std::vector<EstimatorStatus> status;
  double max_update_ms = 0;
  int max_ba_iterations = 0, ba_solves = 0, ba_capped = 0;
};

RunResult run(Estimator& e, const vins_sim::SimData& d, const std::vector<vins_core::ImuSample>& imu) {
  RunResult r;
  int64_t prev = std::numeric_limits<int64_t>::min();
  for (size_t f = 0; f < d.frames.size(); ++f) {
    const auto& fr = d.frames[f];
    const EstimatorStatus s = e.processFrame(fr, vins_sim::imuBetween(imu, prev, fr.stamp_ns));
    prev = fr.stamp_ns;
    r.status.push_back(s);
    if (e.lastTiming().local_ba_ms > 0) {
      ++r.ba_solves;
      r.max_ba_iterations = std::max(r.max_ba_iterations, e.lastTiming().ba_iterations);
      r.ba_capped += e.lastTiming().ba_time_capped;
    }
    if (s == EstimatorStatus::kTracking) {
      r.est.push_back(e.latestState().p);
      r.gt.push_back(d.truth[f].p);
      r.stamps.push_back(fr.stamp_ns);
    }
  }
  return r;
}

// Across every gap of the published trajectory (frames not tracked, around a reset) the estimate moves as far as
// the truth did: the largest |estimated step - true step| [m]. Without re-anchoring the output would restart at the
// origin of a new world, metres away; without dead reckoning it would freeze for the length of the outage.
double worstStepMismatchAcrossGaps(const RunResult& r, double dt, const char* what) {
  double worst = 0;
  int gaps = 0;
  for (size_t i = 1; i < r.est.size(); ++i) {
    if (r.stamps[i] - r.stamps[i - 1] < vins_sim::secToNs(1.5 * dt)) continue;
    ++gaps;
    const double step_est = (r.est[i] - r.est[i - 1]).norm(), step_gt = (r.gt[i] - r.gt[i - 1]).norm();
    std::printf("%s: gap of %.1f s in the output, estimate moved %.3f m, truth %.3f m\n", what,
                (r.stamps[i] - r.stamps[i - 1]) * 1e-9, step_est, step_gt);
    worst = std::max(worst, std::abs(step_est - step_gt));
  }
  EXPECT_GE(gaps, 1) << what << ": no gap in the output, so no reset was seen";
  return worst;
}

// Camera clock jumps (issue 15): see the ClockJump tests.
struct Pass {
  double first_tracking_s = -1;  // data time from the pass's first frame to its first tracked frame
  double ate = 0;                // posyaw ATE [m] of the tracked frames of this pass
  std::vector<EstimatorEvent> first_frame_events;
};

// Feeds the flight with every stamp shifted by offset_ns.
Pass feed(Estimator& e, const vins_sim::SimData& d, int64_t offset_ns) {
  Pass p;
  std::vector<Eigen::Vector3d> est, gt;
  int64_t prev = std::numeric_limits<int64_t>::min();
  for (size_t f = 0; f < d.frames.size(); ++f) {
    vins_core::FeatureFrame fr = d.frames[f];
    std::vector<vins_core::ImuSample> imu = vins_sim::imuBetween(d.imu, prev, fr.stamp_ns);
    prev = fr.stamp_ns;
    fr.stamp_ns += offset_ns;
    for (auto& s : imu) s.t_ns += offset_ns;
    const EstimatorStatus st = e.processFrame(fr, imu);
    if (f == 0) p.first_frame_events = e.takeEvents();
    if (st != EstimatorStatus::kTracking) continue;
    if (p.first_tracking_s < 0) p.first_tracking_s = (d.frames[f].stamp_ns - d.frames[0].stamp_ns) * 1e-9;
    est.push_back(e.latestState().p);
    gt.push_back(d.truth[f].p);
  }
  p.ate = est.size() > 5 ? vins_sim::atePosYaw(est, gt) : 1e9;
  return p;
}

bool hasEvent(const std::vector<EstimatorEvent>& ev, const std::string& name, const std::string& text) {
  for (const auto& x : ev)
    if (x.event == name && x.reason.find(text) != std::string::npos) return true;
  return false;
}

}  // namespace

// 10 Hz frames (the paper's back-end rate) keep the runtime down.
TEST(Estimator, SixtySecondFlightAtePosYawBelowTwoCentimetres) {
  vins_sim::SimOptions so;
  so.duration_s = 60.0;
  so.cam_rate_hz = 10.0;
  const auto d = vins_sim::simulate(vins_sim::Trajectory(), so);
  Estimator e(simConfig(so));
  const RunResult r = run(e, d, d.imu);
  ASSERT_GT(r.est.size(), d.frames.size() * 9 / 10) << "tracked too few frames";
  EXPECT_EQ(e.resetCount(), 0) << e.lastResetReason();
  const vins_sim::PosYaw al = vins_sim::alignPosYaw(r.est, r.gt);
  const double ate = al.rmse;
  const NavState s = e.latestState();
  std::printf("ATE posyaw %.4f m over %zu frames, keyframes %d, b_a err %.4f, b_g err %.5f\n", ate, r.est.size(),
              e.keyframes(), (s.b_a - d.bias_a.back()).norm(), (s.b_g - d.bias_g.back()).norm());
  EXPECT_LT(ate, 0.02);
  EXPECT_LT((s.b_g - d.bias_g.back()).norm(), 0.002);
  // Paper 3.1: at most max_num_iterations (5) Dogleg steps per update; the 2 s cap of simConfig never binds.
  std::printf("local BA: %d solves, at most %d iterations, %d capped\n", r.ba_solves, r.max_ba_iterations,
              r.ba_capped);
  EXPECT_GT(r.ba_solves, 500);
  EXPECT_EQ(r.max_ba_iterations, 5);
  EXPECT_EQ(r.ba_capped, 0);
  EXPECT_TRUE(e.hasPrior());
  EXPECT_FALSE(e.initLog().empty());
  EXPECT_EQ(e.initLog().back().result, InitResult::kSuccess);
  // Landmarks of the window lie on the room's walls, floor or ceiling: median distance 0.08 m measured (points
  // 4-8 m away, depth noise ~ z^2 sigma / baseline); points spread through the room would give ~1 m.
  auto pts = e.landmarks();
  ASSERT_GT(pts.size(), 50u);
  std::vector<double> dist;
  for (auto& p : pts) {
    p = al.R * p + al.t;  // into the simulator's world
    dist.push_back(std::min({std::abs(6 - std::abs(p.x())), std::abs(6 - std::abs(p.y())), std::abs(p.z()),
                             std::abs(4 - p.z())}));
  }
  std::sort(dist.begin(), dist.end());
  std::printf("landmarks: %zu, median distance to the room %.3f m\n", pts.size(), dist[dist.size() / 2]);
  EXPECT_LT(dist[dist.size() / 2], 0.15);
}

TEST(Estimator, StaticStartInitializesAndHolds) {
  vins_sim::SimOptions so;
  so.duration_s = 4.0;
  vins_sim::Trajectory still;
  still.moving = false;
  const auto d = vins_sim::simulate(still, so);
  Estimator e(simConfig(so));
  const RunResult r = run(e, d, d.imu);
  ASSERT_FALSE(r.est.empty()) << (e.initLog().empty() ? "" : e.initLog().back().reason);
  // Initialized on the first full window (11 frames at 20 Hz).
  EXPECT_LE(r.stamps.front(), vins_sim::secToNs(0.55));
  double drift = 0;
  for (const auto& p : r.est) drift = std::max(drift, (p - r.est.front()).norm());
  EXPECT_LT(drift, 0.01);
  EXPECT_LT(e.latestState().v.norm(), 0.01);
}

TEST(Estimator, NanImuBurstResetsAndReinitializes) {
  vins_sim::SimOptions so;
  so.duration_s = 12.0;
  so.cam_rate_hz = 10.0;
  const double dt = 1.0 / so.cam_rate_hz;
  const auto d = vins_sim::simulate(vins_sim::Trajectory(), so);
  auto imu = d.imu;
  for (auto& m : imu)
    if (m.t_ns > vins_sim::secToNs(5.0) && m.t_ns < vins_sim::secToNs(5.2))
      m.acc.x() = std::numeric_limits<double>::quiet_NaN();
  Estimator e(simConfig(so));
  const RunResult r = run(e, d, imu);
  EXPECT_GE(e.resetCount(), 1);
  EXPECT_NE(e.lastResetReason().find("non-finite IMU"), std::string::npos) << e.lastResetReason();
  // Tracking again within 1.5 s of the burst and until the end.
  int last_reset = -1;
  for (size_t i = 0; i < r.status.size(); ++i)
    if (r.status[i] == EstimatorStatus::kReset) last_reset = static_cast<int>(i);
  ASSERT_GE(last_reset, 0);
  EXPECT_LT(last_reset * dt, 5.35);
  for (size_t i = static_cast<size_t>(6.7 / dt); i < r.status.size(); ++i)
    ASSERT_EQ(r.status[i], EstimatorStatus::kTracking) << "frame " << i;
  // No teleport: measured 0.02 m with dead reckoning of the last good state through the reset (0.11 m without).
  EXPECT_LT(worstStepMismatchAcrossGaps(r, dt, "NaN burst"), 0.05);
  std::printf("resets %d (%s)\n", e.resetCount(), e.lastResetReason().c_str());
}

// A blackout longer than max_feature_gap: reset, re-initialization, and the output kept on the truth.
TEST(Estimator, FeatureBlackoutBeyondTheGapLimitResetsAndReinitializes) {
  vins_sim::SimOptions so;
  so.duration_s = 12.0;
  so.cam_rate_hz = 10.0;
  const double dt = 1.0 / so.cam_rate_hz;
  auto d = vins_sim::simulate(vins_sim::Trajectory(), so);
  for (auto& f : d.frames)
    if (f.stamp_ns >= vins_sim::secToNs(5.0) && f.stamp_ns < vins_sim::secToNs(7.0)) f.features.clear();
  EstimatorConfig c = simConfig(so);
  c.max_feature_gap = 1.0;
  Estimator e(c);
  const RunResult r = run(e, d, d.imu);
  EXPECT_EQ(e.resetCount(), 1);
  EXPECT_NE(e.lastResetReason().find("> max_feature_gap 1 s"), std::string::npos) << e.lastResetReason();
  for (size_t i = static_cast<size_t>(8.3 / dt); i < r.status.size(); ++i)
    ASSERT_EQ(r.status[i], EstimatorStatus::kTracking) << "frame " << i;
  bool logged_wait = false;
  for (const auto& a : e.initLog())
    if (a.result == InitResult::kWaiting && a.reason.find("too few features") != std::string::npos) logged_wait = true;
  EXPECT_TRUE(logged_wait);
  const auto events = e.takeEvents();
  int resets = 0, gaps = 0;
  for (const auto& ev : events) {
    resets += ev.event == "reset";
    gaps += ev.event == "feature_gap";
  }
  EXPECT_EQ(resets, 1);
  EXPECT_EQ(gaps, 1);  // bridged first, then given up at the limit
  // No teleport and no freeze: the truth moves about 3 m between the last frame before the blackout and the first
  // frame after re-initialization; the IMU-carried anchor keeps the output on it.
  EXPECT_LT(worstStepMismatchAcrossGaps(r, dt, "feature blackout"), 0.05);
}

// A blackout within max_feature_gap (issue 11): no reset, the state carried by the IMU through it (the output goes
// on at every frame), the window resumes with the features, and the error after it stays small.
TEST(Estimator, ShortFeatureBlackoutIsBridgedByTheImu) {
  vins_sim::SimOptions so;
  so.duration_s = 12.0;
  so.cam_rate_hz = 10.0;
  auto d = vins_sim::simulate(vins_sim::Trajectory(), so);
  for (auto& f : d.frames)
    if (f.stamp_ns >= vins_sim::secToNs(5.0) && f.stamp_ns < vins_sim::secToNs(6.5)) f.features.clear();
  Estimator e(simConfig(so));
  const RunResult r = run(e, d, d.imu);
  EXPECT_EQ(e.resetCount(), 0) << e.lastResetReason();
  EXPECT_EQ(e.featureGaps(), 1);
  std::vector<std::string> kinds;
  for (const auto& ev : e.takeEvents())
    if (ev.event == "feature_gap" || ev.event == "feature_gap_end" || ev.event == "reset") kinds.push_back(ev.event);
  EXPECT_EQ(kinds, (std::vector<std::string>{"feature_gap", "feature_gap_end"}));
  // Tracking (IMU-only inside the gap) from initialization to the end; errors after posyaw alignment.
  const vins_sim::PosYaw al = vins_sim::alignPosYaw(r.est, r.gt);
  double worst_in_gap = 0, worst_after = 0;
  for (size_t i = 0; i < r.stamps.size(); ++i) {
    const double t = r.stamps[i] * 1e-9 - d.frames.front().stamp_ns * 1e-9;
    const double err = (al.R * r.est[i] + al.t - r.gt[i]).norm();
    if (t >= 5.0 && t < 6.5) worst_in_gap = std::max(worst_in_gap, err);
    if (t >= 6.5 && t < 8.5) worst_after = std::max(worst_after, err);
  }
  std::printf("position error (posyaw ATE %.3f m): %.3f m at worst in the 1.5 s gap, %.3f m in the 2 s after it\n",
              al.rmse, worst_in_gap, worst_after);
  EXPECT_GT(r.stamps.size(), d.frames.size() - 15);  // every frame from initialization on has an output
  EXPECT_LT(worst_in_gap, 0.10);
  EXPECT_LT(worst_after, 0.05);
}

TEST(Estimator, DuplicatedOutOfOrderAndEmptyFrames) {
  vins_sim::SimOptions so;
  so.duration_s = 2.0;
  const auto d = vins_sim::simulate(vins_sim::Trajectory(), so);
  Estimator e(simConfig(so));
  int64_t prev = std::numeric_limits<int64_t>::min();
  for (size_t f = 0; f < d.frames.size(); ++f) {
    const auto imu = vins_sim::imuBetween(d.imu, prev, d.frames[f].stamp_ns);
    e.processFrame(d.frames[f], imu);
    if (f == 20) {
      e.processFrame(d.frames[f], {});      // duplicate
      e.processFrame(d.frames[f - 3], {});  // out of order
    }
    prev = d.frames[f].stamp_ns;
  }
  EXPECT_EQ(e.droppedFrames(), 2);
  EXPECT_EQ(e.status(), EstimatorStatus::kTracking);
  // An empty frame with no IMU: no crash; the gap is bridged (no reset) until max_feature_gap.
  vins_core::FeatureFrame empty;
  empty.stamp_ns = d.frames.back().stamp_ns + 50000000;
  EXPECT_NO_THROW(e.processFrame(empty, {}));
  EXPECT_EQ(e.status(), EstimatorStatus::kTracking);
  EXPECT_TRUE(e.bridgingGap());
  EXPECT_EQ(e.resetCount(), 0);
  // Still empty past the limit: reset.
  empty.stamp_ns += static_cast<int64_t>(1e9 * (e.bridgingGap() ? 2.1 : 0.0));
  EXPECT_NO_THROW(e.processFrame(empty, {}));
  EXPECT_NE(e.status(), EstimatorStatus::kTracking);
  EXPECT_EQ(e.resetCount(), 1);
}

// The solver time cap (max_solver_time) ends the solve: with a cap far below one iteration no step is taken.
TEST(Estimator, SolverTimeCapStopsTheLocalBa) {
  vins_sim::SimOptions so;
  so.duration_s = 1.5;
  const auto d = vins_sim::simulate(vins_sim::Trajectory(), so);
  EstimatorConfig c = simConfig(so);
  c.max_solver_time = 1e-9;
  Estimator e(c);
  const RunResult r = run(e, d, d.imu);
  ASSERT_GT(r.ba_solves, 5);
  EXPECT_EQ(r.ba_capped, r.ba_solves);
  EXPECT_EQ(r.max_ba_iterations, 0);
}

// IMU gaps over 50 ms inside a frame interval are integrated, marked, counted and reported as events.
TEST(Estimator, ImuGapOver50msIsMarkedAndWarned) {
  vins_sim::SimOptions so;
  so.duration_s = 4.0;
  so.cam_rate_hz = 10.0;
  const auto d = vins_sim::simulate(vins_sim::Trajectory(), so);
  std::vector<vins_core::ImuSample> imu;
  // 60 ms between samples inside the interval (2.0, 2.1] s; 30 ms inside (3.0, 3.1] is no gap.
  for (const auto& m : d.imu)
    if (!(m.t_ns > vins_sim::secToNs(2.02) && m.t_ns < vins_sim::secToNs(2.08)) &&
        !(m.t_ns > vins_sim::secToNs(3.03) && m.t_ns < vins_sim::secToNs(3.06)))
      imu.push_back(m);
  Estimator e(simConfig(so));
  const RunResult r = run(e, d, imu);
  EXPECT_EQ(e.imuGaps(), 1);
  int gap_events = 0;
  for (const auto& ev : e.takeEvents())
    if (ev.event == "imu_gap") {
      ++gap_events;
      // the frame's time on the IMU clock: camera stamp + td, estimated (the shipped config) from 0
      EXPECT_NEAR(ev.stamp_ns, vins_sim::secToNs(2.1), vins_sim::secToNs(0.01));
      EXPECT_NE(ev.reason.find("60 ms"), std::string::npos) << ev.reason;  // samples 2.020 -> 2.080 s
    }
  EXPECT_EQ(gap_events, 1);
  EXPECT_EQ(e.resetCount(), 0);  // a marked gap is integrated, not a failure
  EXPECT_EQ(r.status.back(), EstimatorStatus::kTracking);
}

// A large accelerometer bias (0.25 m/s^2, not estimated by the initializer) moves the estimate far from the
// preintegrations' linearization point: they are repropagated, and the estimate stays accurate.
TEST(Estimator, LargeBiasChangeRepropagatesThePreintegration) {
  vins_sim::SimOptions so;
  so.duration_s = 20.0;
  so.cam_rate_hz = 10.0;
  so.b_a = Eigen::Vector3d(0.15, -0.12, 0.16);
  const auto d = vins_sim::simulate(vins_sim::Trajectory(), so);
  Estimator e(simConfig(so));
  const RunResult r = run(e, d, d.imu);
  ASSERT_GT(r.est.size(), d.frames.size() * 8 / 10);
  EXPECT_EQ(e.resetCount(), 0) << e.lastResetReason();
  const double ate = vins_sim::alignPosYaw(r.est, r.gt).rmse;
  const double ba_err = (e.latestState().b_a - d.bias_a.back()).norm();
  std::printf("b_a 0.25 m/s^2: %d repropagations, ATE posyaw %.4f m, b_a error %.4f m/s^2\n", e.repropagations(), ate,
              ba_err);
  EXPECT_GE(e.repropagations(), 10);  // every interval of the first window at least
  EXPECT_LT(ate, 0.02);
  EXPECT_LT(ba_err, 0.05);
}

// Camera-IMU time offset (estimate_td, issue 12): frames stamped td before the IMU time they show (camera stamp +
// td = IMU time), features with their tracker-style velocities (unused by the estimator since its velocities are
// predicted from the states, time_offset.h). td starts at 0 and must come within 1 ms of the truth after 10 s of
// tracking; the ATE stays at the level of the offset-free flight (below 2 cm).
// Measured before the predicted velocities and the shifted outlier check (tracker velocities, raw outlier check):
// td 15 ms -> 23.2 ms, worst error after 10 s 8.2 ms, ATE 2.6 cm; td 0 -> 17 ms.
void expectTimeOffsetEstimated(double truth_s) {
  vins_sim::SimOptions so;
  so.duration_s = 20.0;
  so.cam_rate_hz = 10.0;
  so.time_offset_s = truth_s;
  so.feature_velocity = true;
  const vins_sim::Trajectory traj;
  const auto d = vins_sim::simulate(traj, so);
  EstimatorConfig cfg = simConfig(so);
  cfg.estimate_td = true;
  cfg.td = 0.0;
  Estimator e(cfg);
  int64_t prev = std::numeric_limits<int64_t>::min(), first_tracked = -1;
  double worst_late_ms = 0.0;
  std::vector<Eigen::Vector3d> est, gt;
  for (size_t f = 0; f < d.frames.size(); ++f) {
    const auto& fr = d.frames[f];
    const int64_t t_imu = fr.stamp_ns + e.timeOffsetNs();  // the frame re-stamped onto the IMU clock
    const EstimatorStatus s = e.processFrame(fr, vins_sim::imuBetween(d.imu, prev, t_imu));
    prev = t_imu;
    if (s != EstimatorStatus::kTracking) continue;
    if (first_tracked < 0) first_tracked = fr.stamp_ns;
    const double since = (fr.stamp_ns - first_tracked) * 1e-9;
    if (f % 40 == 0) std::printf("t %5.1f s: td %+.3f ms\n", since, 1e3 * e.timeOffset());
    if (since >= 10.0) worst_late_ms = std::max(worst_late_ms, 1e3 * std::abs(e.timeOffset() - truth_s));
    est.push_back(e.latestState().p);
    gt.push_back(traj.at(e.latestState().t_ns * 1e-9).p);  // the state's time: stamp + the td it came in with
  }
  EXPECT_EQ(e.resetCount(), 0) << e.lastResetReason();
  ASSERT_GT(est.size(), d.frames.size() * 8 / 10);
  const double ate = vins_sim::atePosYaw(est, gt);
  std::printf("td truth %+.0f ms: worst |td - truth| after 10 s %.3f ms, final td %+.3f ms, ATE posyaw %.4f m\n",
              1e3 * truth_s, worst_late_ms, 1e3 * e.timeOffset(), ate);
  EXPECT_LT(worst_late_ms, 1.0);
  EXPECT_LT(ate, 0.02);
}

TEST(Estimator, TimeOffsetOfPlus15msIsEstimatedFromShiftedFrames) { expectTimeOffsetEstimated(0.015); }
TEST(Estimator, TimeOffsetOfMinus10msIsEstimatedFromShiftedFrames) { expectTimeOffsetEstimated(-0.010); }

// Issue 12: a minute at rest on the floor with the zero-velocity update on. The parallax never reaches
// keyframe_parallax, so the bounded keyframe interval keeps every IMU interval of the window short, and the
// zero-velocity update holds speed and pose.
// Drift = the largest distance of the estimate from its first tracked position (the truth does not move).
TEST(Estimator, SixtySecondRestOnTheFloorDriftsAtMostFiveMillimetres) {
  vins_sim::Trajectory floor_rest;
  floor_rest.moving = false;
  floor_rest.p0 = Eigen::Vector3d(0.3, -0.2, 0.15);
  vins_sim::SimOptions so;
  // The helpers draw the pixel noise afresh each frame: 0.5 px would be 0.9 px of mean disparity between frames,
  // which a KLT track at rest never shows (0.02 px on the rendered rest of the built-in hover); 0.2 px gives 0.35.
  so.pixel_noise = 0.2;
  so.duration_s = 60.0;
  const auto d = vins_sim::simulate(floor_rest, so);
  EstimatorConfig cfg = simConfig(so);
  cfg.try_zupt = true;  // off in the shipped config (docs/benchmarks.md); this test is the ZUPT's
  Estimator e(cfg);
  const RunResult r = run(e, d, d.imu);
  ASSERT_GT(r.est.size(), d.frames.size() * 9 / 10);
  double drift = 0;
  for (const auto& p : r.est) drift = std::max(drift, (p - r.est.front()).norm());
  const double speed = e.latestState().v.norm();
  std::printf("60 s rest: drift %.2f mm over %zu tracked frames, %d resets, %d keyframes, %d standstill frames, "
              "final speed %.4f m/s\n", 1e3 * drift, r.est.size(), e.resetCount(), e.keyframes(),
              e.standstillFrames(), speed);
  // Measured without the bound and the zero-velocity update (keyframe_max_interval 1e3, try_zupt false): drift
  // 2.6 mm, 2 keyframes (the window's IMU merged into one interval of the whole minute), final speed 0.021 m/s.
  EXPECT_EQ(e.resetCount(), 0);
  EXPECT_LE(drift, 0.005);
  EXPECT_GT(e.standstillFrames(), static_cast<int>(d.frames.size()) * 9 / 10);  // standstill nearly throughout
  EXPECT_LT(speed, 0.005);
}

// Camera clock jumps (issue 15, vins_core/stamp_jump.h): the same simulated flight fed three times, the second
// time with stamps 10 s before the last frame (a restarted bag), the third 30 s after it. Each jump must reset the
// estimator with a "clock_jump" event naming it, and the window must re-initialize and track again within 1 s of
// data, as accurately as the first run; a frame only slightly out of order is still dropped without a reset.
TEST(ClockJump, BackTenAndForwardThirtySecondsResetAndReinitialize) {
  const vins_sim::SimOptions so = [] {
    vins_sim::SimOptions o;
    o.duration_s = 3.0;
    return o;
  }();
  const vins_sim::SimData d = vins_sim::simulate(vins_sim::Trajectory(), so);
  Estimator e(simConfig(so));
  const int64_t span = d.frames.back().stamp_ns - d.frames.front().stamp_ns;
  const int64_t off_a = vins_sim::secToNs(20.0);
  const Pass a = feed(e, d, off_a);
  const int64_t last_a = d.frames.back().stamp_ns + off_a;
  ASSERT_EQ(e.status(), EstimatorStatus::kTracking);
  EXPECT_EQ(e.resetCount(), 0);

  // Restarted bag: the first frame is 10 s before the last one.
  const int64_t off_b = last_a - vins_sim::secToNs(10.0) - d.frames.front().stamp_ns;
  const Pass b = feed(e, d, off_b);
  EXPECT_TRUE(hasEvent(b.first_frame_events, "clock_jump", "stamp jumped back by 10 s"));
  EXPECT_EQ(e.clockJumps(), 1);
  EXPECT_EQ(e.resetCount(), 1);
  EXPECT_EQ(e.droppedFrames(), 0);  // not one frame refused as out of order
  ASSERT_EQ(e.status(), EstimatorStatus::kTracking);

  // A frame 0.1 s back (within the 0.5 s tolerance) is still dropped, without a reset.
  vins_core::FeatureFrame late = d.frames[d.frames.size() - 3];
  late.stamp_ns += off_b;
  e.processFrame(late, {});
  EXPECT_EQ(e.droppedFrames(), 1);
  EXPECT_EQ(e.clockJumps(), 1);
  EXPECT_EQ(e.status(), EstimatorStatus::kTracking);

  // Clock leaps 30 s ahead (> max_stamp_jump 5 s).
  const int64_t off_c = off_b + span + vins_sim::secToNs(30.0);
  const Pass c = feed(e, d, off_c);
  EXPECT_TRUE(hasEvent(c.first_frame_events, "clock_jump", "stamp jumped forward by 30 s"));
  EXPECT_EQ(e.clockJumps(), 2);
  EXPECT_EQ(e.resetCount(), 2);
  ASSERT_EQ(e.status(), EstimatorStatus::kTracking);

  std::printf("first tracked frame after %.2f s (start), %.2f s (after the jump back), %.2f s (after the jump "
              "forward); ATE %.4f / %.4f / %.4f m\n",
              a.first_tracking_s, b.first_tracking_s, c.first_tracking_s, a.ate, b.ate, c.ate);
  EXPECT_GE(b.first_tracking_s, 0.0);
  EXPECT_LE(b.first_tracking_s, 1.0);
  EXPECT_GE(c.first_tracking_s, 0.0);
  EXPECT_LE(c.first_tracking_s, 1.0);
  EXPECT_LT(b.ate, 0.05);
  EXPECT_LT(c.ate, 0.05);
  EXPECT_LT(b.ate, 2.0 * a.ate + 0.01);
}
