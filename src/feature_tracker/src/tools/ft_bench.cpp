// ft_bench: runs the stereo front end (no ROS) over an ASL folder, prints per-frame statistics and the median / p95
// of every module, optionally writes timing_frontend.csv (docs/architecture.md). A benchmark, not a test.
//   ft_bench --asl DIR --config CFG [--no-imu-prediction] [--max-cnt N] [--csv FILE] [--threads N] [--quiet]
//            [--max-frames N]   (the first N pairs only, e.g. under valgrind --tool=callgrind)
//            [--no-retain-memory] (skip retainFreedMemory(), which the node and nodelet call, for comparison)
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "vins_core/asl_reader.h"
#include "vins_core/bench_stats.h"
#include "feature_tracker/memory_policy.h"
#include "feature_tracker/tracker.h"

using namespace feature_tracker;
using namespace vins_core;

namespace {

void usage() {
  std::cerr << "usage: ft_bench --asl DIR --config CFG [--no-imu-prediction] [--max-cnt N] [--csv FILE]\n"
               "                [--threads N] [--quiet] [--gyro-bias BX,BY,BZ] [--max-frames N]\n"
               "                [--no-retain-memory]\n";
}

struct Options {
  std::string asl, config, csv;
  bool no_pred = false, quiet = false, retain = true;
  int max_cnt = -1, threads = 1, max_frames = -1;
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();
};

// -1 to go on, else the exit code (help, or a bad argument).
int parseArgs(int argc, char** argv, Options* o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&](const char* what) -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "ft_bench: " << a << " needs " << what << "\n";
        std::exit(2);
      }
      return argv[++i];
    };
    try {
      if (a == "--asl") o->asl = next("a folder");
      else if (a == "--config") o->config = next("a YAML file");
      else if (a == "--csv") o->csv = next("a file");
      else if (a == "--no-imu-prediction") o->no_pred = true;
      else if (a == "--quiet") o->quiet = true;
      else if (a == "--no-retain-memory") o->retain = false;
      else if (a == "--max-cnt") o->max_cnt = std::stoi(next("a number"));
      else if (a == "--threads") o->threads = std::stoi(next("a number"));
      else if (a == "--max-frames") o->max_frames = std::stoi(next("a number"));
      else if (a == "--gyro-bias") {
        const std::string s = next("BX,BY,BZ");
        if (std::sscanf(s.c_str(), "%lf,%lf,%lf", &o->bias.x(), &o->bias.y(), &o->bias.z()) != 3)
          throw std::invalid_argument(s);
      } else if (a == "-h" || a == "--help") {
        usage();
        return 0;
      } else {
        std::cerr << "ft_bench: unknown argument " << a << "\n";
        usage();
        return 2;
      }
    } catch (const std::exception&) {
      std::cerr << "ft_bench: bad value for " << a << "\n";
      return 2;
    }
  }
  if (o->asl.empty() || o->config.empty()) {
    usage();
    return 2;
  }
  return -1;
}

// What the run over the frames collects. The counts skip the first frame (it has nothing to track).
struct Run {
  SeriesTable rows;  // per frame: wall ms per module, then thread CPU ms per module, the frame's and the process's
  std::vector<double> guess_err, epi;
  long klt_attempted = 0, klt_failed = 0, prev_sum = 0, tracked_sum = 0, feat_sum = 0, stereo_sum = 0;
  int frames = 0, bad_frames = 0, pred_frames = 0;
};

// Thread CPU: the calling thread only. Process CPU: every thread, so OpenCV workers (--threads > 1) show up.
double cpuMs(clockid_t clock) {
  timespec ts;
  clock_gettime(clock, &ts);
  return 1e3 * ts.tv_sec + 1e-6 * ts.tv_nsec;
}

void addFrame(const FrontendTiming& t, const TrackingStats& s, double cpu_ms, double proc_ms, Run* run) {
  ++run->frames;
  const std::pair<const char*, double> row_values[] = {
      {"prediction", t.prediction_ms},      {"tracking", t.tracking_ms},   {"stereo", t.stereo_ms},
      {"detection", t.detection_ms},        {"ransac", t.ransac_ms},       {"total", t.total_ms},
      {"predict_cpu", t.prediction_cpu_ms}, {"track_cpu", t.tracking_cpu_ms}, {"stereo_cpu", t.stereo_cpu_ms},
      {"detect_cpu", t.detection_cpu_ms},   {"ransac_cpu", t.ransac_cpu_ms}, {"total_cpu", cpu_ms},
      {"process_cpu", proc_ms}};
  for (const auto& [name, v] : row_values) run->rows.add(name, v);
  if (run->frames > 1) {
    run->klt_attempted += s.klt_attempted;
    run->klt_failed += s.klt_lost + s.flow_back_rejected;
    run->prev_sum += s.prev_features;
    run->tracked_sum += s.tracked;
    run->feat_sum += t.num_features;
    run->stereo_sum += t.num_stereo;
    if (s.klt_attempted > s.klt_lost) run->guess_err.push_back(s.mean_guess_error_px);
    run->pred_frames += s.prediction_used ? 1 : 0;
  }
  run->epi.insert(run->epi.end(), s.epipolar_px.begin(), s.epipolar_px.end());
}

// Tracks every pair, handing over the IMU up to one sample past it (the predictor interpolates the last interval).
Run trackAll(StereoTracker& tracker, const AslSequence& seq, bool quiet, std::ofstream& out) {
  Run run;
  size_t imu_i = 0;
  if (!quiet)
    std::printf("%-20s %5s %5s %4s %5s %5s %5s %6s %7s %7s\n", "stamp_ns", "feat", "trkd", "new", "stereo", "lost",
                "fback", "ransac", "guess", "total_ms");
  for (const AslStereoFrame& fr : seq.frames) {
    while (imu_i < seq.imu.size() && seq.imu[imu_i].t_ns <= fr.stamp_ns) {
      tracker.addImu(seq.imu[imu_i].t_ns, seq.imu[imu_i].gyr);
      ++imu_i;
    }
    if (imu_i < seq.imu.size()) {
      tracker.addImu(seq.imu[imu_i].t_ns, seq.imu[imu_i].gyr);
      ++imu_i;
    }
    double cpu_ms = 0, proc_ms = 0;
    try {
      const cv::Mat l = loadGray(fr.left_path), r = loadGray(fr.right_path);
      const double c0 = cpuMs(CLOCK_THREAD_CPUTIME_ID), p0 = cpuMs(CLOCK_PROCESS_CPUTIME_ID);
      tracker.track(fr.stamp_ns, l, r);
      cpu_ms = cpuMs(CLOCK_THREAD_CPUTIME_ID) - c0;
      proc_ms = cpuMs(CLOCK_PROCESS_CPUTIME_ID) - p0;
    } catch (const std::exception& e) {
      std::cerr << "ft_bench: skipped frame " << fr.stamp_ns << ": " << e.what() << "\n";
      ++run.bad_frames;
      continue;
    }
    const FrontendTiming& t = tracker.lastTiming();
    const TrackingStats& s = tracker.lastStats();
    if (out)
      out << fr.stamp_ns << "," << t.prediction_ms << "," << t.tracking_ms << "," << t.stereo_ms << ","
          << t.detection_ms << "," << t.ransac_ms << "," << t.total_ms << "," << (t.detected ? 1 : 0) << ","
          << t.num_features << "," << t.num_stereo << "\n";
    if (!quiet)
      std::printf("%-20lld %5d %5d %4d %5d %5d %5d %6d %7.3f %7.3f\n", static_cast<long long>(fr.stamp_ns),
                  t.num_features, s.tracked, s.detected, t.num_stereo, s.klt_lost, s.flow_back_rejected,
                  s.ransac_left_rejected + s.ransac_right_rejected + s.ransac_stereo_rejected, s.mean_guess_error_px,
                  t.total_ms);
    addFrame(t, s, cpu_ms, proc_ms, &run);
  }
  return run;
}

// The table of every module, the ratios, and the SUMMARY line vins-tools bench frontend reads.
void printReport(const Run& run, const TrackerConfig& cfg, const AslSequence& seq, int threads, bool retained) {
  const int n = std::max(1, run.frames - 1);
  std::printf("\nft_bench: %d frames (%d skipped, %d unpaired rows), max_cnt %d, prediction %s (used on %d frames), "
              "OpenCV threads %d, freed memory %s\n",
              run.frames, run.bad_frames, seq.unpaired_rows, cfg.max_cnt, cfg.use_imu_prediction ? "on" : "off",
              run.pred_frames, threads, retained ? "retained" : "returned to the kernel");
  std::printf("%-12s %9s %9s %9s\n", "module", "mean_ms", "median_ms", "p95_ms");
  // Thread CPU rows after the wall rows: what the frame costs when the machine is shared (wall time includes
  // waiting for a core).
  for (const std::string& name : run.rows.names()) {
    const SeriesStats st = seriesStats(run.rows[name]);
    std::printf("%-12s %9.3f %9.3f %9.3f\n", name.c_str(), st.mean, st.median, st.p95);
  }
  const double klt_fail_rate = run.klt_attempted ? static_cast<double>(run.klt_failed) / run.klt_attempted : 0.0;
  const double ge = mean(run.guess_err);
  const double features_per_frame = static_cast<double>(run.feat_sum) / n;
  const double stereo_ratio = run.feat_sum ? static_cast<double>(run.stereo_sum) / run.feat_sum : 0.0;
  const double survival = run.prev_sum ? static_cast<double>(run.tracked_sum) / run.prev_sum : 0.0;
  std::printf("features/frame %.1f, stereo ratio %.3f, survival %.3f, KLT failure rate %.4f, "
              "initial-guess error %.3f px, median epipolar %.3f px\n",
              features_per_frame, stereo_ratio, survival, klt_fail_rate, ge, quantile(run.epi, 0.5));
  JsonLine j;
  const SeriesTable& rows = run.rows;
  auto median = [&rows](const char* name) { return quantile(rows[name], 0.5); };
  auto p95 = [&rows](const char* name) { return quantile(rows[name], 0.95); };
  j.add("frames", run.frames).add("skipped", run.bad_frames).add("prediction", cfg.use_imu_prediction);
  j.add("max_cnt", cfg.max_cnt).add("median_total_ms", median("total")).add("p95_total_ms", p95("total"));
  j.add("median_cpu_ms", median("total_cpu")).add("p95_cpu_ms", p95("total_cpu"));
  j.add("median_process_cpu_ms", median("process_cpu")).add("p95_process_cpu_ms", p95("process_cpu"));
  j.add("mean_total_ms", mean(rows["total"]));
  for (const char* m : {"prediction", "tracking", "stereo", "detection", "ransac"})
    j.add(std::string("median_") + m + "_ms", median(m));
  const std::pair<const char*, const char*> cpu_medians[] = {{"median_prediction_cpu_ms", "predict_cpu"},
      {"median_tracking_cpu_ms", "track_cpu"}, {"median_stereo_cpu_ms", "stereo_cpu"},
      {"median_detection_cpu_ms", "detect_cpu"}};
  for (const auto& [key, name] : cpu_medians) j.add(key, median(name));
  j.add("p95_detection_cpu_ms", p95("detect_cpu")).add("median_ransac_cpu_ms", median("ransac_cpu"));
  j.add("features_per_frame", features_per_frame, "%.2f").add("stereo_ratio", stereo_ratio).add("survival", survival);
  j.add("klt_failure_rate", klt_fail_rate, "%.5f").add("guess_error_px", ge);
  j.add("median_epipolar_px", quantile(run.epi, 0.5)).add("prediction_frames", run.pred_frames);
  j.add("retain_memory", retained);
  std::printf("SUMMARY %s\n", j.str().c_str());
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  const int rc = parseArgs(argc, argv, &o);
  if (rc >= 0) return rc;
  cv::setNumThreads(o.threads);
  const bool retained = o.retain && retainFreedMemory();  // as the node and the nodelet do

  TrackerConfig cfg;
  AslSequence seq;
  try {
    cfg = TrackerConfig::load(o.config);
    seq = loadAslSequence(o.asl, static_cast<int64_t>(cfg.stereo_sync_tolerance_ms * 1e6));
  } catch (const std::exception& e) {
    std::cerr << "ft_bench: " << e.what() << "\n";
    return 1;
  }
  if (o.no_pred) cfg.use_imu_prediction = false;
  if (o.max_cnt > 0) cfg.max_cnt = o.max_cnt;
  if (seq.frames.empty()) {
    std::cerr << "ft_bench: " << o.asl << ": no stereo pairs\n";
    return 1;
  }
  if (o.max_frames > 0 && static_cast<size_t>(o.max_frames) < seq.frames.size()) seq.frames.resize(o.max_frames);
  if (seq.imu.empty() && cfg.use_imu_prediction)
    std::cerr << "ft_bench: warning: " << seq.root << " has no imu0/data.csv, tracking without prediction\n";

  StereoTracker tracker(cfg);
  tracker.setGyroBias(o.bias);
  std::ofstream out;
  if (!o.csv.empty()) {
    out.open(o.csv);
    if (!out) {
      std::cerr << "ft_bench: cannot write " << o.csv << "\n";
      return 1;
    }
    out << "stamp_ns,prediction_ms,tracking_ms,stereo_ms,detection_ms,ransac_ms,total_ms,detected,num_features,"
           "num_stereo\n";
  }
  const Run run = trackAll(tracker, seq, o.quiet, out);
  if (run.frames == 0) {
    std::cerr << "ft_bench: no frame could be processed\n";
    return 1;
  }
  printReport(run, cfg, seq, o.threads, retained);
  return run.bad_frames == run.frames ? 1 : 0;
}
