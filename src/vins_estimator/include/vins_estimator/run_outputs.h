// Writers of the files of one run (docs/architecture.md "Outputs of one run"), shared by the nodelets and the
// offline runner so both produce byte-compatible results. ROS-free.
#pragma once

#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <string>

#include "vins_core/feature_frame.h"
#include "vins_core/timing.h"
#include "vins_estimator/estimator.h"
#include "vins_estimator/init_log.h"
#include "vins_estimator/measurement_buffer.h"
#include "vins_estimator/nav_state.h"
#include "vins_estimator/pose_covariance.h"

namespace vins_estimator {

// What summary.json holds. init_time_s < 0 means the run never initialized.
struct RunSummary {
  std::string source;              // bag, ASL folder or "ros"
  std::string runner;              // "vins_offline" or "nodelet"
  int64_t frames = 0;              // feature frames given to the estimator
  int64_t keyframes = 0;
  int64_t resets = 0;
  int64_t imu_samples = 0;
  int64_t dropped_frames = 0;      // images or feature frames skipped (unpaired, bad, out of order)
  int64_t dropped_imu = 0;         // IMU samples skipped (out of order, non-finite, memory limit)
  // Faults (issue 15), also in dropped_frames: oldest frames dropped for a full queue, frames without IMU.
  int64_t queue_overflow_frames = 0, imu_outage_frames = 0;
  int64_t imu_outages = 0;         // IMU outages (each ends in a reset once the IMU is back)
  int64_t stale_outputs = 0;       // episodes of imu_propagate marked stale (no window update for camera_timeout)
  double latency_max_ms = 0.0;     // largest latency_ms of timing_backend.csv
  double stamp_latency_max_ms = 0.0;  // largest stamp_latency_ms of timing_backend.csv
  double first_frame_s = -1.0;     // stamp of the first frame [s]
  double init_time_s = -1.0;       // first successful initialization minus first frame [s]
  double data_s = 0.0;             // span of the data processed [s]
  double wall_s = 0.0, cpu_s = 0.0;  // process wall and CPU time spent in the run
  bool imu_prediction = true;
  // Front end's stereo calibration check (feature_tracker/stereo_calibration_check.h), where the runner has the
  // tracker in process: accepted stereo matches, their median epipolar distance, the share the check rejected,
  // and how many windows of frames warned.
  int64_t stereo_matches = 0;
  double stereo_epipolar_median_px = 0.0, stereo_epipolar_rejected_share = 0.0;
  int64_t stereo_calibration_warnings = 0;
};

// Process CPU time (user + system) [s], for summary.json and the real-time factor.
double processCpuSeconds();

// Opens every file of a run in `dir` (created with its parents). Throws std::runtime_error naming the path when a
// file cannot be written. Lines are flushed as they are written so that an interrupted run leaves valid files.
class RunOutputs {
 public:
  explicit RunOutputs(const std::string& dir);
  ~RunOutputs();
  RunOutputs(const RunOutputs&) = delete;
  RunOutputs& operator=(const RunOutputs&) = delete;

  const std::string& dir() const { return dir_; }

  // config_used.yaml: the YAML of `source_yaml` with `overrides` ("section.key" -> YAML scalar text) applied.
  void writeConfigUsed(const std::string& source_yaml, const std::map<std::string, std::string>& overrides);

  void addTrajectory(const NavState& s);     // trajectory.tum (window rate)
  void addImuPropagate(const NavState& s);   // imu_propagate.tum (IMU rate)
  // extrinsics.csv: T_b_c of both cameras after the update (window rate, while tracking), the online estimate when
  // estimate_extrinsic is true, the configured constant otherwise.
  void addExtrinsics(int64_t stamp_ns, const Eigen::Matrix4d& T_b_c0, const Eigen::Matrix4d& T_b_c1);
  // covariance.csv: stamp_ns, the gauge frame and the upper triangle of the 9x9 covariance of [p theta v]
  // (covarianceHeader()).
  void addCovariance(int64_t stamp_ns, const StateCovariance& c);
  void addFrontendTiming(int64_t stamp_ns, const vins_core::FrontendTiming& t);
  // latency_ms: wall time from the frame's arrival at the back end (MeasurementBuffer) to the end of its update and
  // publish; stamp_latency_ms: from the frame's capture (its stamp, as the IMU stream delivered it:
  // stream_clock.h) to the same point, i.e. also transport and front end.
  void addBackendTiming(int64_t stamp_ns, const vins_core::BackendTiming& t, double latency_ms,
                        double stamp_latency_ms);
  void addInitAttempt(const InitAttempt& a);
  void addEvent(int64_t stamp_ns, const std::string& event, const std::string& reason);
  void writeSummary(const RunSummary& s);    // summary.json (rewritten each call)
  void flush();

  // TUM line `t tx ty tz qx qy qz qw` (t in seconds), the one formatter of both trajectory files.
  static std::string tumLine(const NavState& s);
  // `stamp_ns,anchor_stamp_ns,anchor_px..anchor_qw,cov_px_px,cov_px_py,...,cov_vz_vz`: the window's oldest frame
  // (the gauge: the covariance is conditioned on its position and yaw), then the row-major upper triangle over
  // px py pz rx ry rz vx vy vz (world frame; r = rotation about the world axes [rad], R_est = Exp(r) R_true;
  // units m^2, rad^2, (m/s)^2).
  static std::string covarianceHeader();

  // After each Estimator::processFrame: backend timing, the trajectory line (when tracking), the new init attempts
  // and the estimator's events; keeps the counters of `summary` (frames, keyframes, resets, init time, latency).
  // Call it right after the update's publish: the latencies of `m` end now.
  void recordUpdate(const Measurement& m, EstimatorStatus status, Estimator& est, RunSummary* summary);
  void addEvents(const std::vector<EstimatorEvent>& events);

 private:
  struct File;
  std::string dir_;
  std::unique_ptr<File> traj_, imu_, fe_, be_, init_, events_, ext_, cov_, td_;  // td_: time_offset.csv
  int64_t imu_lines_ = 0;
  size_t init_written_ = 0;  // entries of Estimator::initLog() already written
};

}  // namespace vins_estimator
