// Back-end benchmark (issue 5, not a test): the estimator on synthetic feature-level data (window 10, 200
// features, 20 Hz stereo, 200 Hz IMU), wall and thread CPU time per update, per module. ROS-free.
//   vins_backend_bench [--config YAML] [--seconds S] [--features N] [--window N] [--max-solver-time S]
//                      [--sigma-px PX] [--cam-rate HZ] [--seed N] [--small-gain G]
//                      [--relinearize-marginalization 1] (the keyframe prior linearized again after the solve)
// Also prints where the local BA's time goes (Problem build and ceres::Solve in thread CPU, Ceres' Summary split)
// and the ATE after posyaw alignment, so speed changes can be weighed against accuracy.
#include <sys/resource.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <limits>
#include <string>
#include <vector>

#include "../../test/sim_helpers.h"
#include "vins_core/bench_stats.h"
#include "vins_core/stopwatch.h"
#include "vins_estimator/estimator.h"

namespace {

using vins_core::seriesStats;
using vins_core::threadCpuMs;

int usage(const char* why) {
  std::fprintf(stderr, "vins_backend_bench: %s\nusage: vins_backend_bench [--config YAML] [--seconds S] "
                       "[--features N] [--window N] [--max-solver-time S] [--sigma-px PX] [--cam-rate HZ] [--seed N] [--small-gain G]\n"
                       "       [--relinearize-marginalization 1]\n", why);
  return 2;
}

struct Options {
  std::string config;
  vins_sim::SimOptions sim;  // --seconds, --features, --cam-rate, --seed (of the synthetic noise and landmarks)
  int window = 10;
  double solver_time = -1, sigma = -1;
  double small_gain = -1;  // SmallGainStop threshold (0 = off); default: the config's
  bool relinearize_marginalization = false;  // EstimatorConfig::marginalize_from_solve off
};

// -1 to go on, else the exit code.
int parseArgs(int argc, char** argv, Options* o) {
  // Default: the repository's config, found from this source file (src/vins_estimator/src/tools/).
  o->config = std::string(__FILE__);
  o->config = o->config.substr(0, o->config.rfind("/src/vins_estimator/")) + "/config/euroc/euroc_stereo_imu.yaml";
  o->sim.duration_s = 30.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) return usage(("missing value after " + a).c_str());
    const std::string v = argv[++i];
    try {
      if (a == "--config") o->config = v;
      else if (a == "--seconds") o->sim.duration_s = std::stod(v);
      else if (a == "--features") o->sim.max_features = std::stoi(v);
      else if (a == "--window") o->window = std::stoi(v);
      else if (a == "--max-solver-time") o->solver_time = std::stod(v);
      else if (a == "--sigma-px") o->sigma = std::stod(v);
      else if (a == "--cam-rate") o->sim.cam_rate_hz = std::stod(v);
      else if (a == "--seed") o->sim.seed = std::stoul(v);
      else if (a == "--small-gain") o->small_gain = std::stod(v);
      else if (a == "--relinearize-marginalization") o->relinearize_marginalization = std::stoi(v) != 0;
      else return usage(("unknown option " + a).c_str());
    } catch (const std::exception&) {
      return usage(("bad value for " + a + ": " + v).c_str());
    }
  }
  if (o->sim.duration_s <= 2 || o->sim.max_features < 30 || o->window < 2)
    return usage("need --seconds > 2, --features >= 30, --window >= 2");
  return -1;
}

// What the flight collects per update (a frame processed while tracking): the table's rows (wall, then thread
// CPU, then the local BA's split) and the other counts; and the positions for the ATE.
struct Flight {
  vins_core::SeriesTable rows;
  std::vector<double> landmarks, iters, blocks, jac_evals, total_kf, total_nonkf;
  int tracked = 0, capped = 0, resets = 0, keyframes = 0;
  std::vector<Eigen::Vector3d> est_p, gt_p;
};

void addUpdate(const vins_core::BackendTiming& t, double cpu_ms, Flight* fl) {
  ++fl->tracked;
  const std::pair<const char*, double> row_values[] = {
      {"triangulation", t.triangulation_ms},           {"local_ba", t.local_ba_ms},
      {"marginalization", t.marginalization_ms},       {"total", t.total_ms},
      {"triangulation_cpu", t.triangulation_cpu_ms},   {"local_ba_cpu", t.local_ba_cpu_ms},
      {"marginalization_cpu", t.marginalization_cpu_ms}, {"total_cpu", cpu_ms},
      {"ba_build_cpu", t.ba_build_cpu_ms},             {"ba_solve_cpu", t.ba_solve_cpu_ms},
      {"ceres_preprocessor", t.ceres_preprocessor_ms}, {"ceres_minimizer", t.ceres_minimizer_ms},
      {"ceres_linear_solver", t.ceres_linear_solver_ms}, {"ceres_residual_eval", t.ceres_residual_ms},
      {"ceres_jacobian_eval", t.ceres_jacobian_ms},    {"ceres_postprocessor", t.ceres_postprocessor_ms},
      {"covariance_cpu", t.covariance_cpu_ms}};
  for (const auto& [name, v] : row_values) fl->rows.add(name, v);
  fl->landmarks.push_back(t.num_landmarks);
  fl->iters.push_back(t.ba_iterations);
  fl->jac_evals.push_back(t.ba_jacobian_evals);
  (t.keyframe ? fl->total_kf : fl->total_nonkf).push_back(cpu_ms);
  fl->blocks.push_back(t.num_residual_blocks);
  fl->capped += t.ba_time_capped;
}

Flight fly(const vins_estimator::EstimatorConfig& cfg, const vins_sim::SimData& d) {
  vins_estimator::Estimator est(cfg);
  Flight fl;
  int64_t prev = std::numeric_limits<int64_t>::min();
  for (size_t fi = 0; fi < d.frames.size(); ++fi) {
    const auto& f = d.frames[fi];
    const auto imu = vins_sim::imuBetween(d.imu, prev, f.stamp_ns);
    prev = f.stamp_ns;
    const double c0 = threadCpuMs();
    const bool was_tracking = est.status() == vins_estimator::EstimatorStatus::kTracking;
    const auto s = est.processFrame(f, imu);
    const double c1 = threadCpuMs();
    if (s == vins_estimator::EstimatorStatus::kTracking) {
      fl.est_p.push_back(est.latestState().p);
      fl.gt_p.push_back(d.truth[fi].p);
    }
    if (was_tracking && s == vins_estimator::EstimatorStatus::kTracking) addUpdate(est.lastTiming(), c1 - c0, &fl);
  }
  fl.resets = est.resetCount();
  fl.keyframes = est.keyframes();
  return fl;
}

void printReport(const Options& o, const Flight& fl) {
  std::printf("backend bench: %.0f s synthetic flight at %.0f Hz, window %d, max %d features, %d updates, %d resets, "
              "keyframes %d\n", o.sim.duration_s, o.sim.cam_rate_hz, o.window, o.sim.max_features, fl.tracked, fl.resets,
              fl.keyframes);
  std::printf("%-20s %10s %10s %10s\n", "module", "median_ms", "p95_ms", "mean_ms");
  // Thread CPU rows after the wall rows: what the load of a shared machine inflates least.
  for (const std::string& name : fl.rows.names()) {
    const vins_core::SeriesStats s = seriesStats(fl.rows[name]);
    std::printf("%-20s %10.2f %10.2f %10.2f\n", name.c_str(), s.median, s.p95, s.mean);
  }
  std::printf("landmarks_in_ba median %.0f\n", seriesStats(fl.landmarks).median);
  std::printf("residual_blocks_in_ba median %.0f\n", seriesStats(fl.blocks).median);
  std::printf("ba_iterations mean %.2f, jacobian evaluations mean %.2f, capped_by_time %d of %d\n",
              seriesStats(fl.iters).mean, seriesStats(fl.jac_evals).mean, fl.capped, fl.tracked);
  std::printf("update_split total_cpu median: keyframe updates %.2f ms (%zu), other updates %.2f ms (%zu)\n",
              seriesStats(fl.total_kf).median, fl.total_kf.size(), seriesStats(fl.total_nonkf).median,
              fl.total_nonkf.size());
  if (!fl.est_p.empty()) std::printf("ate_posyaw_m %.4f\n", vins_sim::atePosYaw(fl.est_p, fl.gt_p));
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  const int rc = parseArgs(argc, argv, &o);
  if (rc >= 0) return rc;
  vins_estimator::EstimatorConfig cfg;
  try {
    cfg = vins_estimator::EstimatorConfig::load(o.config);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vins_backend_bench: %s\n", e.what());
    return 1;
  }
  cfg.window_size = o.window;
  if (o.solver_time > 0) cfg.max_solver_time = o.solver_time;
  if (o.sigma > 0) cfg.reprojection_sigma_px = o.sigma;
  if (o.small_gain >= 0) cfg.ba_small_gain = o.small_gain;
  if (o.relinearize_marginalization) cfg.marginalize_from_solve = false;
  cfg.calib = vins_sim::simCalib();
  cfg.imu = vins_sim::imuNoise(o.sim);
  const Flight fl = fly(cfg, vins_sim::simulate(vins_sim::Trajectory(), o.sim));
  printReport(o, fl);
  return fl.tracked > 0 ? 0 : 1;
}
