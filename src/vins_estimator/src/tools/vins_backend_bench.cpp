// Back-end benchmark (issue 5, not a test): the estimator on synthetic feature-level data (window 10, 200
// features, 20 Hz stereo, 200 Hz IMU), wall and thread CPU time per update, per module. ROS-free.
//   vins_backend_bench [--config YAML] [--seconds S] [--features N] [--window N] [--max-solver-time S]
//                      [--sigma-px PX] [--cam-rate HZ] [--seed N] [--small-gain G]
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
                       "[--features N] [--window N] [--max-solver-time S] [--sigma-px PX] [--cam-rate HZ] [--seed N] [--small-gain G]\n", why);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  // Default: the repository's config, found from this source file (src/vins_estimator/src/tools/).
  std::string config = std::string(__FILE__);
  config = config.substr(0, config.rfind("/src/vins_estimator/")) + "/config/euroc/euroc_stereo_imu.yaml";
  double seconds = 30.0;
  int features = 200, window = 10;
  double solver_time = -1, sigma = -1, cam_rate = 20.0;
  unsigned seed = 7;  // of the synthetic noise and landmarks
  double small_gain = -1;  // SmallGainStop threshold (0 = off); default: the config's
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) return usage(("missing value after " + a).c_str());
    const std::string v = argv[++i];
    try {
      if (a == "--config") config = v;
      else if (a == "--seconds") seconds = std::stod(v);
      else if (a == "--features") features = std::stoi(v);
      else if (a == "--window") window = std::stoi(v);
      else if (a == "--max-solver-time") solver_time = std::stod(v);
      else if (a == "--sigma-px") sigma = std::stod(v);
      else if (a == "--cam-rate") cam_rate = std::stod(v);
      else if (a == "--seed") seed = std::stoul(v);
      else if (a == "--small-gain") small_gain = std::stod(v);
      else return usage(("unknown option " + a).c_str());
    } catch (const std::exception&) {
      return usage(("bad value for " + a + ": " + v).c_str());
    }
  }
  if (seconds <= 2 || features < 30 || window < 2) return usage("need --seconds > 2, --features >= 30, --window >= 2");
  vins_estimator::EstimatorConfig cfg;
  try {
    cfg = vins_estimator::EstimatorConfig::load(config);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vins_backend_bench: %s\n", e.what());
    return 1;
  }
  vins_sim::SimOptions so;
  so.duration_s = seconds;
  so.max_features = features;
  so.cam_rate_hz = cam_rate;
  so.seed = seed;
  cfg.window_size = window;
  if (solver_time > 0) cfg.max_solver_time = solver_time;
  if (sigma > 0) cfg.reprojection_sigma_px = sigma;
  if (small_gain >= 0) cfg.ba_small_gain = small_gain;
  cfg.calib = vins_sim::simCalib();
  cfg.imu = vins_sim::imuNoise(so);
  const vins_sim::SimData d = vins_sim::simulate(vins_sim::Trajectory(), so);
  vins_estimator::Estimator est(cfg);
  // Per update: the table's rows (wall, then thread CPU, then the local BA's split) and the other counts.
  vins_core::SeriesTable rows;
  std::vector<double> landmarks, iters, blocks, jac_evals, total_kf, total_nonkf;
  int64_t prev = std::numeric_limits<int64_t>::min();
  int tracked = 0, capped = 0;
  std::vector<Eigen::Vector3d> est_p, gt_p;
  for (size_t fi = 0; fi < d.frames.size(); ++fi) {
    const auto& f = d.frames[fi];
    const auto imu = vins_sim::imuBetween(d.imu, prev, f.stamp_ns);
    prev = f.stamp_ns;
    const double c0 = threadCpuMs();
    const bool was_tracking = est.status() == vins_estimator::EstimatorStatus::kTracking;
    const auto s = est.processFrame(f, imu);
    const double c1 = threadCpuMs();
    if (s == vins_estimator::EstimatorStatus::kTracking) {
      est_p.push_back(est.latestState().p);
      gt_p.push_back(d.truth[fi].p);
    }
    if (!was_tracking || s != vins_estimator::EstimatorStatus::kTracking) continue;  // updates only
    ++tracked;
    const auto& t = est.lastTiming();
    const std::pair<const char*, double> row_values[] = {
        {"triangulation", t.triangulation_ms},           {"local_ba", t.local_ba_ms},
        {"marginalization", t.marginalization_ms},       {"total", t.total_ms},
        {"triangulation_cpu", t.triangulation_cpu_ms},   {"local_ba_cpu", t.local_ba_cpu_ms},
        {"marginalization_cpu", t.marginalization_cpu_ms}, {"total_cpu", c1 - c0},
        {"ba_build_cpu", t.ba_build_cpu_ms},             {"ba_solve_cpu", t.ba_solve_cpu_ms},
        {"ceres_preprocessor", t.ceres_preprocessor_ms}, {"ceres_minimizer", t.ceres_minimizer_ms},
        {"ceres_linear_solver", t.ceres_linear_solver_ms}, {"ceres_residual_eval", t.ceres_residual_ms},
        {"ceres_jacobian_eval", t.ceres_jacobian_ms},    {"ceres_postprocessor", t.ceres_postprocessor_ms}};
    for (const auto& [name, v] : row_values) rows.add(name, v);
    landmarks.push_back(t.num_landmarks);
    iters.push_back(t.ba_iterations);
    jac_evals.push_back(t.ba_jacobian_evals);
    (t.keyframe ? total_kf : total_nonkf).push_back(c1 - c0);
    blocks.push_back(t.num_residual_blocks);
    capped += t.ba_time_capped;
  }
  std::printf("backend bench: %.0f s synthetic flight at %.0f Hz, window %d, max %d features, %d updates, %d resets, "
              "keyframes %d\n", seconds, cam_rate, window, features, tracked, est.resetCount(), est.keyframes());
  std::printf("%-20s %10s %10s %10s\n", "module", "median_ms", "p95_ms", "mean_ms");
  auto row = [](const char* name, const std::vector<double>& v) {
    const vins_core::SeriesStats s = seriesStats(v);
    std::printf("%-20s %10.2f %10.2f %10.2f\n", name, s.median, s.p95, s.mean);
  };
  // Thread CPU rows after the wall rows: what the load of a shared machine inflates least.
  for (const std::string& name : rows.names()) row(name.c_str(), rows[name]);
  const vins_core::SeriesStats l = seriesStats(landmarks);
  std::printf("landmarks_in_ba median %.0f\n", l.median);
  std::printf("residual_blocks_in_ba median %.0f\n", seriesStats(blocks).median);
  std::printf("ba_iterations mean %.2f, jacobian evaluations mean %.2f, capped_by_time %d of %d\n",
              seriesStats(iters).mean, seriesStats(jac_evals).mean, capped, tracked);
  std::printf("update_split total_cpu median: keyframe updates %.2f ms (%zu), other updates %.2f ms (%zu)\n",
              seriesStats(total_kf).median, total_kf.size(), seriesStats(total_nonkf).median, total_nonkf.size());
  if (!est_p.empty()) std::printf("ate_posyaw_m %.4f\n", vins_sim::atePosYaw(est_p, gt_p));
  return tracked > 0 ? 0 : 1;
}
