// Faults in flight (issue 15) on the ROS-free cores, wired as both runners wire them (MeasurementBuffer ->
// Estimator::process -> ImuPropagator): IMU stop and return, camera stop and return, and a back end slowed on
// purpose until the frame queue bound is hit. Each asserts the event, the recovery against ground truth (numbers
// printed) and that the pipeline keeps running.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <thread>

#include "sim_helpers.h"
#include "vins_estimator/estimator.h"
#include "vins_estimator/measurement_buffer.h"
#include "vins_estimator/propagator.h"

using namespace vins_estimator;

namespace {

const std::string kConfig = std::string(VINS_SOURCE_DIR) + "/config/euroc/euroc_stereo_imu.yaml";

// The shared config (its fault keys included) with the simulator's calibration and noise.
EstimatorConfig simConfig(const vins_sim::SimOptions& so) { return vins_sim::estimatorConfig(kConfig, so); }

vins_sim::SimData flight(double seconds) {
  vins_sim::SimOptions so;
  so.duration_s = seconds;
  return vins_sim::simulate(vins_sim::Trajectory(), so);
}

struct Span {  // [from, to) in seconds after the first frame; empty by default
  double from = 1e9, to = 1e9;
  Span() = default;
  Span(double f, double t) : from(f), to(t) {}
  bool has(int64_t t_ns, int64_t t0_ns) const {
    const double t = (t_ns - t0_ns) * 1e-9;
    return t >= from && t < to;
  }
};

// One runner: the buffer, the estimator and the IMU-rate output, fed in arrival order (an IMU sample arrives at its
// stamp, a frame 30 ms after its stamp: the tracker's time). Frames are processed as soon as they are complete.
struct Runner {
  explicit Runner(const EstimatorConfig& cfg) : est(cfg), prop(Eigen::Vector3d(0, 0, cfg.imu.g_norm)) {
    buffer.setLimits(bufferLimits(cfg));
    prop.setNoise(cfg.imu);
    prop.setFaultLimits(cfg.camera_timeout, cfg.imu_timeout);
  }

  void run(const vins_sim::SimData& d, const Span& no_imu, const Span& no_camera) {
    const int64_t t0 = d.frames.front().stamp_ns, lag = vins_sim::secToNs(0.03);
    for (size_t f = 0; f < d.frames.size(); ++f) truth[d.frames[f].stamp_ns] = f;
    size_t f = 0;
    for (const vins_core::ImuSample& s : d.imu) {
      for (; f < d.frames.size() && d.frames[f].stamp_ns + lag <= s.t_ns; ++f)
        if (!no_camera.has(d.frames[f].stamp_ns, t0)) buffer.addFrame(d.frames[f]);
      drain(d);
      if (no_imu.has(s.t_ns, t0)) continue;
      buffer.addImu(s);
      prop.addImu(s.t_ns, s.acc, s.gyr);
      take(prop.takeEvents());
      if (prop.stale()) {
        max_stale_sigma_p = std::max(max_stale_sigma_p, std::sqrt(prop.covariance().P.topLeftCorner<3, 3>().trace()));
        last_stale = prop.state();
      }
      drain(d);
    }
  }

  void drain(const vins_sim::SimData& d) {
    Measurement m;
    while (buffer.tryPop(&m)) {
      take(buffer.takeEvents());
      const EstimatorStatus st = est.process(m);
      take(est.takeEvents());
      if (st == EstimatorStatus::kTracking) {
        prop.reset(est.latestState(), est.latestCovariance(), !est.bridgingGap());
        stamps.push_back(m.frame.stamp_ns);
        est_p.push_back(est.latestState().p);
        gt_p.push_back(d.truth[truth.at(m.frame.stamp_ns)].p);
      } else if (st == EstimatorStatus::kReset) {
        prop.clear();
      }
      take(prop.takeEvents());
    }
    take(buffer.takeEvents());
  }

  void take(const std::vector<EstimatorEvent>& ev) { events.insert(events.end(), ev.begin(), ev.end()); }
  int count(const std::string& name) const {
    return static_cast<int>(std::count_if(events.begin(), events.end(), [&](const auto& e) { return e.event == name; }));
  }
  void print() const {
    for (const auto& e : events)
      if (e.event != "init" && e.event != "standstill" && e.event != "standstill_end")
        std::printf("  event %s at %.3f s: %s\n", e.event.c_str(), e.stamp_ns * 1e-9, e.reason.c_str());
  }
  // Tracked output with stamps in [from, to) s after t0: posyaw ATE [m] against the truth, and the count.
  double ate(int64_t t0, double from, double to, size_t* n) const {
    std::vector<Eigen::Vector3d> e, g;
    for (size_t i = 0; i < stamps.size(); ++i) {
      const double t = (stamps[i] - t0) * 1e-9;
      if (t < from || t >= to) continue;
      e.push_back(est_p[i]);
      g.push_back(gt_p[i]);
    }
    *n = e.size();
    return e.size() > 5 ? vins_sim::atePosYaw(e, g) : 1e9;
  }
  double firstTrackedAfter(int64_t t0, double from) const {
    for (int64_t s : stamps)
      if ((s - t0) * 1e-9 >= from) return (s - t0) * 1e-9;
    return -1;
  }

  MeasurementBuffer buffer;
  Estimator est;
  ImuPropagator prop;
  std::map<int64_t, size_t> truth;  // frame stamp -> index
  std::vector<EstimatorEvent> events;
  std::vector<int64_t> stamps;
  std::vector<Eigen::Vector3d> est_p, gt_p;
  double max_stale_sigma_p = 0;
  NavState last_stale;
};

// A flight through a Runner with the given outages; its fault events printed.
std::unique_ptr<Runner> runFlight(const vins_sim::SimData& d, const Span& no_imu, const Span& no_camera) {
  auto r = std::make_unique<Runner>(simConfig(vins_sim::SimOptions()));
  r->run(d, no_imu, no_camera);
  r->print();
  return r;
}

}  // namespace

// The IMU stops for 1 s (5x imu_timeout) while the cameras go on: frames are dropped with an event instead of
// waiting forever, and when the IMU is back the estimator resets once and re-initializes on the new IMU.
TEST(Faults, ImuStopsForOneSecondFramesDroppedThenResetAndReinitialize) {
  const vins_sim::SimData d = flight(6.0);
  const int64_t t0 = d.frames.front().stamp_ns;
  const std::unique_ptr<Runner> run = runFlight(d, Span(2.0, 3.0), Span());
  const Runner& r = *run;
  size_t n_before = 0, n_after = 0;
  const double ate_before = r.ate(t0, 0.0, 2.0, &n_before), ate_after = r.ate(t0, 3.0, 10.0, &n_after);
  const double back = r.firstTrackedAfter(t0, 3.0);
  std::printf("IMU outage 2.0-3.0 s: %lld frames dropped, %d outage reset(s), tracking again at %.2f s; ATE posyaw "
              "%.4f m before (%zu frames), %.4f m after (%zu frames)\n",
              static_cast<long long>(r.buffer.outageFrames()), r.est.imuOutageResets(), back, ate_before, n_before,
              ate_after, n_after);
  EXPECT_EQ(r.count("imu_outage"), 1);
  EXPECT_EQ(r.count("imu_outage_end"), 1);
  EXPECT_EQ(r.buffer.imuOutages(), 1);
  // 20 frames have their stamps in the hole (20 Hz); those before 2.0 + imu_timeout waited, then went too.
  EXPECT_GE(r.buffer.outageFrames(), 18);
  EXPECT_LE(r.buffer.outageFrames(), 21);
  EXPECT_EQ(r.buffer.pendingFrames(), 0u);  // nothing left waiting for IMU that never comes
  EXPECT_EQ(r.est.imuOutageResets(), 1);
  EXPECT_EQ(r.est.resetCount(), 1) << r.est.lastResetReason();
  EXPECT_EQ(r.buffer.droppedImu(), 0);
  ASSERT_EQ(r.est.status(), EstimatorStatus::kTracking);
  EXPECT_GT(back, 3.0);
  EXPECT_LT(back, 3.8);  // a new window of 11 frames fills in 0.55 s
  EXPECT_LT(ate_before, 0.02);
  EXPECT_LT(ate_after, 0.03);
  EXPECT_GT(n_after, 30u);
}

// The cameras stop for 0.8 s (< max_feature_gap) while the IMU goes on: imu_propagate continues from the last state,
// marked stale with a growing covariance and still close to the truth; the window resumes without a reset.
TEST(Faults, CameraStopsForEightTenthsOfASecondOutputStaleThenWindowResumes) {
  const vins_sim::SimData d = flight(6.0);
  const int64_t t0 = d.frames.front().stamp_ns;
  const std::unique_ptr<Runner> run = runFlight(d, Span(), Span(2.5, 3.3));
  const Runner& r = *run;
  size_t n_before = 0, n_after = 0;
  const double ate_before = r.ate(t0, 0.0, 2.5, &n_before), ate_after = r.ate(t0, 3.3, 10.0, &n_after);
  // The stale output's last position against the truth at its stamp (the trajectory's posyaw alignment).
  const vins_sim::PosYaw al = vins_sim::alignPosYaw(r.est_p, r.gt_p);
  const double t_stale = (r.last_stale.t_ns - t0) * 1e-9;
  // The simulator's clock starts at 0 with the first frame: the analytic truth at the stale output's stamp.
  const Eigen::Vector3d truth_p = vins_sim::Trajectory().at(r.last_stale.t_ns * 1e-9).p;
  const double stale_err = (al.R * r.last_stale.p + al.t - truth_p).norm();
  size_t k = 0;  // the first frame after the outage
  while (k < d.frames.size() && (d.frames[k].stamp_ns - t0) * 1e-9 < 3.3 - 1e-6) ++k;
  ASSERT_LT(k, d.frames.size());
  std::printf("camera outage 2.5-3.3 s: %d stale episode(s), stale output until %.3f s, position error there %.3f m, "
              "sigma_p grew to %.4f m; resets %d; ATE posyaw %.4f m before (%zu frames), %.4f m after (%zu)\n",
              r.prop.staleEpisodes(), t_stale, stale_err, r.max_stale_sigma_p, r.est.resetCount(), ate_before,
              n_before, ate_after, n_after);
  EXPECT_EQ(r.count("stale_output"), 1);
  EXPECT_EQ(r.count("stale_output_end"), 1);
  EXPECT_EQ(r.count("feature_gap_end"), 1);  // "frame interval of 0.85 s bridged by the IMU"
  EXPECT_EQ(r.est.resetCount(), 0) << r.est.lastResetReason();
  EXPECT_NEAR(t_stale, 3.3, 0.06);  // the output went on through the outage (to the first frame back + 30 ms)
  EXPECT_GT(r.max_stale_sigma_p, 1e-4);  // covariance valid and grown although pose_covariance is off
  EXPECT_LT(stale_err, 0.05);
  EXPECT_LT(ate_before, 0.02);
  EXPECT_LT(ate_after, 0.03);
  EXPECT_EQ(r.firstTrackedAfter(t0, 3.3), (d.frames[k].stamp_ns - t0) * 1e-9);  // the first frame back is tracked
  EXPECT_GT(n_after, 40u);
}

// The back end is slowed on purpose (a 60 ms sleep after every update, a solve 3x slower than the 20 Hz frames
// allow; the flight is fed 2x faster than real time): the queue fills to max_queued_frames and from then on drops
// its oldest frame with an event, the latency stays bounded, no IMU sample is lost and the estimator keeps tracking.
TEST(Faults, SlowedBackEndHitsTheQueueBoundDropsOldestFramesAndKeepsTracking) {
  const vins_sim::SimData d = flight(5.0);
  EstimatorConfig cfg = simConfig(vins_sim::SimOptions());
  Estimator est(cfg);
  MeasurementBuffer buffer;
  buffer.setLimits(bufferLimits(cfg));
  std::map<int64_t, size_t> truth;
  for (size_t f = 0; f < d.frames.size(); ++f) truth[d.frames[f].stamp_ns] = f;
  std::atomic<bool> done{false};
  std::thread producer([&] {  // sensor callbacks at 2x real time
    const auto wall0 = std::chrono::steady_clock::now();
    size_t f = 0;
    for (const vins_core::ImuSample& s : d.imu) {
      std::this_thread::sleep_until(wall0 + std::chrono::nanoseconds((s.t_ns - d.imu.front().t_ns) / 2));
      buffer.addImu(s);
      for (; f < d.frames.size() && d.frames[f].stamp_ns <= s.t_ns; ++f) buffer.addFrame(d.frames[f]);
    }
    done = true;
  });
  std::vector<Eigen::Vector3d> est_p, gt_p;
  std::vector<EstimatorEvent> events;
  double max_latency_ms = 0, max_period_ms = 0;
  int processed = 0;
  Measurement m;
  while (!done || buffer.pendingFrames() > 0) {
    if (!buffer.waitPop(&m, std::chrono::milliseconds(50))) continue;
    const auto start = std::chrono::steady_clock::now();
    const EstimatorStatus st = est.process(m);
    std::this_thread::sleep_for(std::chrono::milliseconds(60));  // the deliberately slow solve
    max_latency_ms = std::max(max_latency_ms, 1e-6 * (steadyNowNs() - m.arrival_ns));
    max_period_ms = std::max(
        max_period_ms, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    ++processed;
    for (const auto& e : buffer.takeEvents()) events.push_back(e);
    if (st != EstimatorStatus::kTracking) continue;
    est_p.push_back(est.latestState().p);
    gt_p.push_back(d.truth[truth.at(m.frame.stamp_ns)].p);
  }
  producer.join();
  for (const auto& e : buffer.takeEvents()) events.push_back(e);
  const int overflow_events = static_cast<int>(
      std::count_if(events.begin(), events.end(), [](const auto& e) { return e.event == "queue_overflow"; }));
  const double ate = est_p.size() > 5 ? vins_sim::atePosYaw(est_p, gt_p) : 1e9;
  std::printf("slowed back end: %zu frames in, %d processed, %lld dropped oldest-first (%d events, first: %s), most "
              "waiting %zu (bound %d), IMU dropped %lld; latency max %.0f ms, update period max %.0f ms; tracked %zu, "
              "ATE posyaw %.4f m, resets %d\n",
              d.frames.size(), processed, static_cast<long long>(buffer.overflowFrames()), overflow_events,
              events.empty() ? "-" : events.front().reason.c_str(), buffer.maxPendingFrames(), cfg.max_queued_frames,
              static_cast<long long>(buffer.droppedImu()), max_latency_ms, max_period_ms, est_p.size(), ate,
              est.resetCount());
  EXPECT_EQ(buffer.maxPendingFrames(), static_cast<size_t>(cfg.max_queued_frames));  // reached, never exceeded
  EXPECT_GT(buffer.overflowFrames(), 20);
  EXPECT_EQ(overflow_events, buffer.overflowFrames());
  EXPECT_EQ(processed + buffer.overflowFrames(), static_cast<int64_t>(d.frames.size()));  // every frame accounted
  EXPECT_EQ(buffer.droppedImu(), 0);
  // Bounded: a frame waits behind at most max_queued_frames updates (+1 for the one in progress).
  EXPECT_LT(max_latency_ms, (cfg.max_queued_frames + 1.5) * max_period_ms);
  EXPECT_EQ(est.resetCount(), 0) << est.lastResetReason();
  EXPECT_EQ(est.status(), EstimatorStatus::kTracking);
  EXPECT_GE(est_p.size(), 10u);  // 23-31 measured; fewer on a loaded machine (slower updates, more dropped)
  EXPECT_LT(ate, 0.05);
}
