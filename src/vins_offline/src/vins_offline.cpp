// vins_offline: the whole VINS-Stereo pipeline (StereoTracker -> MeasurementBuffer -> Estimator, ImuPropagator) on a
// bag or an ASL folder, with no roscore, as fast as the CPU allows and deterministically: one thread, inputs in time
// order, and (unless --realtime-solver-cap) no wall-clock cap on the Ceres solve, so the same input gives the same
// trajectory. Writes the run outputs of docs/architecture.md into --output.
//
//   vins_offline --config CFG (--asl DIR | --bag FILE) --output DIR [--no-imu-prediction] [--realtime-solver-cap]
//   vins_offline --config CFG (--asl DIR | --bag FILE) --check   (validate config and input only; vins-tools demo
//                                                                 runs it before starting roslaunch)
//   vins_offline --config CFG --features DIR --output DIR   (the estimator alone on externally tracked features,
//                                                           layout in vins_estimator/feature_csv.h)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <thread>

#include "feature_tracker/memory_policy.h"
#include "feature_tracker/opencv_threads.h"
#include "feature_tracker/stereo_calibration_check.h"
#include "feature_tracker/tracker.h"
#include "feature_source.h"
#include "vins_core/dataset_source.h"
#include "vins_core/ros/bag_source.h"
#include "vins_core/ros/feature_msg.h"
#include "vins_estimator/estimator.h"
#include "vins_estimator/measurement_buffer.h"
#include "vins_core/stamp_jump.h"
#include "vins_estimator/propagator.h"
#include "vins_estimator/run_outputs.h"

namespace {

constexpr const char* kUsage =
    "usage: vins_offline --config CFG (--asl DIR | --bag FILE | --features DIR) --output DIR [--no-imu-prediction]\n"
    "                    [--realtime-solver-cap] [--rate R] [--quiet]\n"
    "       vins_offline --config CFG (--asl DIR | --bag FILE) --check\n"
    "  --config FILE          VINS-Stereo YAML (e.g. config/euroc/euroc_stereo_imu.yaml)\n"
    "  --asl DIR              EuRoC/ASL folder (DIR or DIR/mav0 with cam0, cam1, imu0)\n"
    "  --bag FILE             ROS 1 bag with the configured image0/image1/imu topics\n"
    "  --features DIR         externally tracked features: DIR/features.csv (timestamp_ns,camera,id,u,v in\n"
    "                         distorted pixels) and DIR/imu0/data.csv (ASL); the estimator runs without the front end\n"
    "  --output DIR           run outputs (trajectory.tum, imu_propagate.tum, timing_*.csv, ...)\n"
    "  --no-imu-prediction    front end without the eq. 1-5 KLT prediction\n"
    "  --realtime-solver-cap  keep the config's max_solver_time (faster on slow machines, not deterministic)\n"
    "  --rate R               play the input at R x real time by its stamps, as rosbag play -r R (default: as fast\n"
    "                         as the CPU allows); same results, the CPU cost of live input (vins-tools bench timing)\n"
    "  --check                check the config and the input (topics, counts, image size), write nothing, exit\n";

struct Args {
  std::string config, asl, bag, features, output;
  bool imu_prediction = true, solver_cap = false, quiet = false, check = false;
  double rate = 0.0;  // --rate: 0 = unpaced
};

bool parseArgs(int argc, char** argv, Args* a, std::string* err) {
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto value = [&](std::string* dst) {
      if (i + 1 >= argc) {
        *err = k + " needs a value";
        return false;
      }
      *dst = argv[++i];
      return true;
    };
    if (k == "--config") {
      if (!value(&a->config)) return false;
    } else if (k == "--asl") {
      if (!value(&a->asl)) return false;
    } else if (k == "--bag") {
      if (!value(&a->bag)) return false;
    } else if (k == "--features") {
      if (!value(&a->features)) return false;
    } else if (k == "--output") {
      if (!value(&a->output)) return false;
    } else if (k == "--no-imu-prediction") {
      a->imu_prediction = false;
    } else if (k == "--realtime-solver-cap") {
      a->solver_cap = true;
    } else if (k == "--rate") {
      std::string v;
      if (!value(&v)) return false;
      char* end = nullptr;
      a->rate = std::strtod(v.c_str(), &end);
      if (end == v.c_str() || *end != '\0' || !(a->rate > 0.0) || !std::isfinite(a->rate)) {
        *err = "--rate needs a positive number, got " + v;
        return false;
      }
    } else if (k == "--quiet") {
      a->quiet = true;
    } else if (k == "--check") {
      a->check = true;
    } else if (k == "-h" || k == "--help") {
      std::cout << kUsage;
      std::exit(0);
    } else {
      *err = "unknown argument " + k;
      return false;
    }
  }
  if (a->config.empty()) *err = "--config is required";
  else if (a->asl.empty() + a->bag.empty() + a->features.empty() != 2)
    *err = "give exactly one of --asl DIR, --bag FILE or --features DIR";
  else if (a->output.empty() && !a->check) *err = "--output is required";
  return err->empty();
}

// The pipeline in one thread. A stereo pair waits until an IMU sample after its stamp has been fed (or the input
// ends), so the eq. 1-5 prediction always sees the whole interval, whatever the message order in the bag.
class OfflinePipeline {
 public:
  OfflinePipeline(const feature_tracker::TrackerConfig& tcfg, const vins_estimator::EstimatorConfig& ecfg,
                  vins_estimator::RunOutputs* out, vins_estimator::RunSummary* summary, bool quiet)
      : tracker_(tcfg), estimator_(ecfg), propagator_(Eigen::Vector3d(0, 0, ecfg.imu.g_norm)), out_(out),
        summary_(summary), quiet_(quiet), imu_timeout_ns_(vins_estimator::bufferLimits(ecfg).imu_timeout_ns) {
    propagator_.setNoise(ecfg.imu);
    propagator_.setFaultLimits(ecfg.camera_timeout, ecfg.imu_timeout);
    tracker_.setTimeOffset(ecfg.td);
    buffer_.setTimeOffsetNs(estimator_.timeOffsetNs());
    buffer_.setLimits(vins_estimator::bufferLimits(ecfg));
  }

  void imu(int64_t t, const Eigen::Vector3d& acc, const Eigen::Vector3d& gyr) {
    if (acc.allFinite() && gyr.allFinite() &&
        vins_core::classifyStampJump(last_imu_ns_, t, 1e9) == vins_core::StampJump::kBack)
      restartImuTimeline(t);
    if (!acc.allFinite() || !gyr.allFinite() || t <= last_imu_ns_) {
      ++summary_->dropped_imu;
      out_->addEvent(t, "dropped_imu", !acc.allFinite() || !gyr.allFinite() ? "non-finite sample"
                                                                             : "not after the previous sample");
      return;
    }
    last_imu_ns_ = t;
    ++summary_->imu_samples;
    tracker_.addImu(t, gyr);
    buffer_.addImu({t, acc, gyr});
    propagator_.addImu(t, acc, gyr);
    if (propagator_.initialized()) out_->addImuPropagate(propagator_.state());
    takeFaultEvents();
    // A pair's gyro interval ends at stamp + td on the IMU clock (camera stamp + td = IMU time).
    while (!pending_.empty() && pending_.front().t + tracker_.timeOffsetNs() < t) {
      trackPair(pending_.front());
      pending_.pop_front();
    }
    drain();
  }

  void stereo(int64_t t, const cv::Mat& left, const cv::Mat& right) {
    if (last_imu_ns_ > t + tracker_.timeOffsetNs()) {  // IMU already past the stamp: nothing to wait for
      trackPair({t, left, right});
      drain();
      return;
    }
    pending_.push_back({t, left, right});
    // No IMU for imu_timeout before this pair: the IMU is out. The waiting pairs go on now (the ROS tracker's
    // FrameGate releases a held pair after its wait too), so the buffer declares the outage as it happens
    // (imu_outage) and drops them, and the images are not held in memory until the IMU returns.
    if (last_imu_ns_ != INT64_MIN && t + tracker_.timeOffsetNs() - last_imu_ns_ > imu_timeout_ns_) {
      flushPending();
      takeFaultEvents();
    }
  }

  // An externally tracked frame (--features): straight into the buffer, through the same float32 message encoding.
  void features(const vins_core::FeatureFrame& frame) {
    buffer_.addFrame(vins_core::decode(vins_core::encode(frame)), vins_estimator::steadyNowNs());
    drain();
  }

  void skipped(const std::string& what, const std::string& reason) {
    ++summary_->dropped_frames;
    out_->addEvent(last_imu_ns_, "dropped_frame", what + ": " + reason);
    if (!quiet_) std::cerr << "vins_offline: skipped " << what << ": " << reason << "\n";
  }

  void finish() {
    flushPending();
    takeFaultEvents();
    summary_->stereo_matches = calib_check_.matches();
    summary_->stereo_epipolar_median_px = calib_check_.medianPx();
    summary_->stereo_epipolar_rejected_share = calib_check_.rejectedShare();
    summary_->stereo_calibration_warnings = calib_check_.warnings();
    summary_->dropped_frames += buffer_.droppedFrames();
    summary_->dropped_imu += buffer_.droppedImu();
    summary_->queue_overflow_frames = buffer_.overflowFrames();
    summary_->imu_outage_frames = buffer_.outageFrames();
    summary_->imu_outages = buffer_.imuOutages();
    summary_->stale_outputs = propagator_.staleEpisodes();
  }

  const vins_estimator::Estimator& estimator() const { return estimator_; }

 private:
  struct Pair {
    int64_t t;
    cv::Mat left, right;
  };

  // IMU clock jumped back (sequences played back to back): pairs of the old timeline are tracked with what IMU
  // they had, the propagator stops; tracker and estimator reset on the first pair of the new timeline.
  void restartImuTimeline(int64_t t) {
    flushPending();
    out_->addEvent(t, "clock_jump", "IMU " + vins_core::describeStampJump(last_imu_ns_, t, 1e9));
    propagator_.clear();
    last_imu_ns_ = INT64_MIN;
  }

  // Every waiting pair tracked with the IMU it has (the rest of its gyro interval is not coming), then solved.
  void flushPending() {
    for (const Pair& p : pending_) trackPair(p);
    pending_.clear();
    drain();
  }

  // Overflow and outage events of the buffer and the propagator, into events.jsonl.
  void takeFaultEvents() {
    out_->addEvents(buffer_.takeEvents());
    out_->addEvents(propagator_.takeEvents());
  }

  void trackPair(const Pair& p) {
    const int64_t arrival = vins_estimator::steadyNowNs();  // latency from the pair entering the pipeline
    vins_core::FeatureFrame frame;
    try {
      frame = tracker_.track(p.t, p.left, p.right);
    } catch (const feature_tracker::ImageError& e) {
      skipped("stereo pair at " + std::to_string(p.t) + " ns", e.what());
      return;
    }
    out_->addFrontendTiming(p.t, tracker_.lastTiming());
    const std::string calib = calib_check_.add(tracker_.lastStats());
    if (!calib.empty()) {
      out_->addEvent(p.t, "stereo_calibration", calib);
      std::cerr << "vins_offline: warning: " << calib << "\n";
    }
    // Through the feature message's float32 encoding, as the nodelets exchange it: same input, same numbers, so
    // the offline trajectory equals the pipeline's instead of drifting apart from rounding at 1e-8.
    buffer_.addFrame(vins_core::decode(vins_core::encode(frame)), arrival);
  }

  void drain() {
    vins_estimator::Measurement m;
    while (buffer_.tryPop(&m)) {
      takeFaultEvents();
      const vins_estimator::EstimatorStatus st = estimator_.process(m);
      out_->recordUpdate(m, st, estimator_, summary_);
      if (st == vins_estimator::EstimatorStatus::kTracking) {
        const vins_estimator::NavState s = estimator_.latestState();
        propagator_.reset(s, estimator_.latestCovariance(), !estimator_.bridgingGap());
        tracker_.setGyroBias(s.b_g);  // the bias feedback of /vins_estimator/bias
        tracker_.setTimeOffset(estimator_.timeOffset());  // and of /vins_estimator/td
      }
      // After every frame, as the nodelet does: the initializer may correct td too (Estimator::refillForTd).
      buffer_.setTimeOffsetNs(estimator_.timeOffsetNs());  // the next frames' intervals end at stamp + td
      if (st == vins_estimator::EstimatorStatus::kReset) {
        propagator_.clear();
        if (!quiet_) std::cerr << "vins_offline: reset: " << estimator_.lastResetReason() << "\n";
      }
    }
  }

  feature_tracker::StereoTracker tracker_;
  vins_estimator::MeasurementBuffer buffer_;
  vins_estimator::Estimator estimator_;
  vins_estimator::ImuPropagator propagator_;
  vins_estimator::RunOutputs* out_;
  vins_estimator::RunSummary* summary_;
  feature_tracker::StereoCalibrationCheck calib_check_;
  std::deque<Pair> pending_;
  int64_t last_imu_ns_ = INT64_MIN;
  bool quiet_;
  int64_t imu_timeout_ns_;  // estimator.imu_timeout: pairs stop waiting for the IMU (stereo())
};

}  // namespace

namespace {

vins_core::InputSpec inputSpec(const feature_tracker::TrackerConfig& tcfg, const std::string& config) {
  vins_core::InputSpec spec;
  spec.imu_topic = tcfg.imu_topic;
  spec.image0_topic = tcfg.image0_topic;
  spec.image1_topic = tcfg.image1_topic;
  spec.pair_tolerance_ns = static_cast<int64_t>(tcfg.stereo_sync_tolerance_ms * 1e6);
  spec.cam0 = tcfg.calib.cam0;
  spec.cam1 = tcfg.calib.cam1;
  spec.config_file = config;
  spec.image_bit_depth = tcfg.image_bit_depth;
  return spec;
}

// Every input check happens here, before any output is written (throws naming the file, topic or line).
std::unique_ptr<vins_core::Source> openSource(const Args& args, const vins_core::InputSpec& spec,
                                              const vins_core::StereoCalib& calib) {
  if (!args.asl.empty()) return std::make_unique<vins_core::AslSource>(args.asl, spec);
  if (!args.features.empty()) return std::make_unique<vins_offline::FeatureSource>(args.features, spec, calib);
  return std::make_unique<vins_core::BagSource>(args.bag, spec);
}

void printSummary(const vins_estimator::RunSummary& summary) {
  std::fprintf(stderr,
               "vins_offline: %lld frames, %lld keyframes, %lld resets, init %s, %.1f s of data in %.1f s wall "
               "(%.1f s CPU)\n",
               static_cast<long long>(summary.frames), static_cast<long long>(summary.keyframes),
               static_cast<long long>(summary.resets),
               summary.init_time_s >= 0 ? (std::to_string(summary.init_time_s) + " s after the first frame").c_str()
                                        : "never",
               summary.data_s, summary.wall_s, summary.cpu_s);
}

// --rate: each message is handed on when the wall clock reaches its stamp's place in the input, scaled by the rate
// (rosbag play's schedule: the first message at once, stamps jumping back restart the schedule). The pipeline
// sleeps in between as it does on live input; only the wall time and the CPU cost change, not the results.
class Pacer {
 public:
  explicit Pacer(double rate) : rate_(rate) {}
  void waitFor(int64_t stamp_ns) {
    if (rate_ <= 0.0) return;
    const auto now = std::chrono::steady_clock::now();
    if (first_ns_ == INT64_MIN || stamp_ns < last_ns_) {
      first_ns_ = stamp_ns;
      start_ = now;
    }
    last_ns_ = stamp_ns;
    const auto due = start_ + std::chrono::nanoseconds(static_cast<int64_t>((stamp_ns - first_ns_) / rate_));
    if (due > now) std::this_thread::sleep_until(due);
  }

 private:
  double rate_;
  int64_t first_ns_ = INT64_MIN, last_ns_ = INT64_MIN;
  std::chrono::steady_clock::time_point start_;
};

// Streams the source through the pipeline into the run outputs; 3 on a read error mid-run.
int runPipeline(const Args& args, vins_core::Source* source, const feature_tracker::TrackerConfig& tcfg,
                const vins_estimator::EstimatorConfig& ecfg, const std::map<std::string, std::string>& overrides,
                std::chrono::steady_clock::time_point wall0, double cpu0) {
  vins_estimator::RunOutputs out(args.output);
  out.writeConfigUsed(args.config, overrides);
  vins_estimator::RunSummary summary;
  summary.runner = "vins_offline";
  summary.source = !args.asl.empty() ? args.asl : !args.bag.empty() ? args.bag : args.features;
  summary.imu_prediction = tcfg.use_imu_prediction;

  OfflinePipeline pipe(tcfg, ecfg, &out, &summary, args.quiet);
  Pacer pacer(args.rate);
  vins_core::Sink sink;
  sink.imu = [&](int64_t t, const Eigen::Vector3d& a, const Eigen::Vector3d& g) {
    pacer.waitFor(t);
    pipe.imu(t, a, g);
  };
  sink.stereo = [&](int64_t t, const cv::Mat& l, const cv::Mat& r) {
    pacer.waitFor(t);
    pipe.stereo(t, l, r);
  };
  sink.features = [&](const vins_core::FeatureFrame& f) {
    pacer.waitFor(f.stamp_ns);
    pipe.features(f);
  };
  sink.skipped = [&](const std::string& w, const std::string& r) { pipe.skipped(w, r); };
  int rc = 0;
  try {
    source->run(sink);
  } catch (const vins_core::DatasetError& e) {
    std::cerr << "vins_offline: error: " << e.what() << "\n";
    rc = 3;
  }
  pipe.finish();
  summary.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  summary.cpu_s = vins_estimator::processCpuSeconds() - cpu0;
  out.writeSummary(summary);
  out.flush();
  if (!args.quiet) printSummary(summary);
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  std::string err;
  if (!parseArgs(argc, argv, &args, &err)) {
    std::cerr << "vins_offline: error: " << err << "\n" << kUsage;
    return 2;
  }
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = vins_estimator::processCpuSeconds();

  feature_tracker::TrackerConfig tcfg;
  vins_estimator::EstimatorConfig ecfg;
  try {
    tcfg = feature_tracker::TrackerConfig::load(args.config);
    ecfg = vins_estimator::EstimatorConfig::load(args.config);
  } catch (const std::exception& e) {
    std::cerr << "vins_offline: error: " << e.what() << "\n";
    return 2;
  }
  feature_tracker::setOpenCvThreads(tcfg.opencv_threads);
  // The heap policy of the tracker node and nodelet (memory_policy.h): OpenCV's per-frame temporaries recycled
  // instead of page-faulted in again (system CPU 1.3 -> 0.6 s on the 65 s embedded default).
  feature_tracker::retainFreedMemory();
  std::map<std::string, std::string> overrides = {{"output_path", "\"" + args.output + "\""}};
  if (!args.imu_prediction) {
    tcfg.use_imu_prediction = false;
    overrides["feature_tracker.use_imu_prediction"] = "false";
  }
  if (!args.solver_cap) {
    // Determinism: a wall-clock cap would make the result depend on the machine's load; the iteration cap
    // (max_num_iterations, paper 3.1) still bounds each solve.
    ecfg.max_solver_time = 1e6;
    overrides["estimator.max_solver_time"] = "1.0e6";
  }

  std::unique_ptr<vins_core::Source> source;
  try {
    source = openSource(args, inputSpec(tcfg, args.config), tcfg.calib);
  } catch (const std::exception& e) {
    std::cerr << "vins_offline: error: " << e.what() << "\n";
    return 3;
  }
  if (args.check) {
    std::cout << "vins_offline: input ok: " << source->describe() << " (config " << args.config << ")\n";
    return 0;
  }
  if (!args.quiet) std::cerr << "vins_offline: " << source->describe() << " -> " << args.output << "\n";
  try {
    return runPipeline(args, source.get(), tcfg, ecfg, overrides, wall0, cpu0);
  } catch (const std::exception& e) {
    std::cerr << "vins_offline: error: " << e.what() << "\n";
    return 4;
  }
}
