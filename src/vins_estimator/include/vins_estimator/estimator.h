// The sliding-window stereo-inertial estimator (paper 2.2, 2.3, 3.1), a coordinator over its parts: the IMU
// interval of each frame (imu_interval.h, eqs. 21-23), the window of N + 1 frames (sliding_window.h, eqs. 16-17),
// landmarks, keyframe choice and eq. 15 triangulation (feature_manager.h), the local BA of eq. 18 (local_ba.h), the
// marginalization prior and the slide (window_prior.h), stereo initialization (initializer.h, eqs. 28-36), failure
// detection, and the reset anchor (reset_anchor.h). ROS-free, single-threaded: one thread calls processFrame().
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "vins_core/feature_frame.h"
#include "vins_core/imu_types.h"
#include "vins_core/stopwatch.h"
#include "vins_core/timing.h"
#include "vins_estimator/estimator_config.h"
#include "vins_estimator/estimator_events.h"
#include "vins_estimator/feature_gap.h"
#include "vins_estimator/feature_manager.h"
#include "vins_estimator/imu_interval.h"
#include "vins_estimator/init_log.h"
#include "vins_estimator/initializer.h"
#include "vins_estimator/local_ba.h"
#include "vins_estimator/measurement_buffer.h"
#include "vins_estimator/nav_state.h"
#include "vins_estimator/pose_covariance.h"
#include "vins_estimator/reset_anchor.h"
#include "vins_estimator/sliding_window.h"
#include "vins_estimator/standstill.h"
#include "vins_estimator/window_prior.h"

namespace vins_estimator {

enum class EstimatorStatus { kInitializing, kTracking, kReset };

class Estimator {
 public:
  explicit Estimator(const EstimatorConfig& cfg);
  ~Estimator();
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;

  // IMU samples must cover (previous frame, frame stamp + timeOffsetNs()] (the frame re-stamped onto the IMU clock);
  // MeasurementBuffer hands them over (with the first sample past that time, used to interpolate to it). Returns
  // kReset for the frame that triggered a reset.
  EstimatorStatus processFrame(const vins_core::FeatureFrame& frame, const std::vector<vins_core::ImuSample>& imu);
  // A frame of MeasurementBuffer: the first one after an IMU outage (imu_restart) first resets the estimator
  // (nothing is carried over the hole: no IMU to dead-reckon it), then processFrame().
  EstimatorStatus process(const Measurement& m);
  EstimatorStatus status() const { return status_; }
  // Newest frame of the window (valid when kTracking); while a feature gap is bridged, its IMU dead reckoning.
  NavState latestState() const;
  // Its marginal covariance (pose_covariance.h; valid = false while not tracking, bridging a gap or when the
  // pose_covariance key is off).
  StateCovariance latestCovariance() const;
  std::vector<Eigen::Vector3d> landmarks() const;  // world points of the window
  const vins_core::BackendTiming& lastTiming() const { return timing_; }
  const std::vector<InitAttempt>& initLog() const { return init_log_; }
  int resetCount() const { return resets_; }
  std::string lastResetReason() const { return last_reset_reason_; }

  // Additions for the runners and tests.
  std::vector<EstimatorEvent> takeEvents() { return events_.take(); }  // events since the last call
  int droppedFrames() const { return dropped_frames_; }
  int imuGaps() const { return imu_.gaps(); }
  int repropagations() const { return repropagations_; }  // preintegrations re-run after a large bias change
  int keyframes() const { return keyframes_; }
  bool bridgingGap() const { return gap_.active(); }  // features lost, state carried by the IMU (feature_gap.h)
  int featureGaps() const { return feature_gaps_; }   // gaps bridged without a reset
  int clockJumps() const { return clock_jumps_; }     // resets for a camera stamp jump (also in resets())
  int imuOutageResets() const { return imu_outage_resets_; }  // resets after an IMU outage (also in resets())
  Eigen::Matrix4d extrinsic(int cam) const { return window_.extrinsicMatrix(cam); }  // T_b_c (estimated or not)
  double timeOffset() const { return window_.td(); }  // td [s], camera stamp + td = IMU time (estimated or not)
  int64_t timeOffsetNs() const { return std::llround(window_.td() * 1e9); }  // what a frame is re-stamped by
  bool hasPrior() const { return prior_.exists(); }
  // Keyframe priors taken from the local BA's solution (marginalize_from_solve) since construction.
  int solvedMarginalizations() const { return solved_marginalizations_; }
  int windowFrames() const { return window_.frames(); }
  Eigen::Vector3d gravity() const { return g_w_; }  // W g = [0 0 g]^T (eq. 20)
  int standstillFrames() const { return standstill_frames_; }  // frames given the zero-velocity constraint

 private:
  // false (counted) for a duplicate or out-of-order frame; camera_ns the frame's own stamp, stamp_ns re-stamped
  bool acceptStamp(int64_t camera_ns, int64_t stamp_ns);
  // While tracking: a frame without enough usable features is bridged by the IMU (true: nothing more to do with
  // it) or, past max_feature_gap, resets. The first usable frame after a gap gets the gap's IMU in `imu`.
  bool handleFeatureGap(const vins_core::FeatureFrame& frame, std::vector<vins_core::ImuSample>* imu);
  // The frame's IMU interval into the window (eqs. 21-23); false when the frame cannot open or extend a window.
  bool takeImu(const vins_core::FeatureFrame& frame, const std::vector<vins_core::ImuSample>& imu);
  bool integrateImu(const vins_core::FeatureFrame& frame, const std::vector<vins_core::ImuSample>& imu,
                    std::string* invalid_reason);
  bool tooFewToInitialize(const vins_core::FeatureFrame& frame);  // logs the attempt and restarts the window
  int addToWindow(const vins_core::FeatureFrame& frame);         // returns its index
  void initializeWindow(int idx, const vins_core::FeatureFrame& frame);
  bool tryInitialize(int idx, const vins_core::FeatureFrame& frame);
  // estimate_td: td += the initializer's correction and the window restarts filling when it exceeds
  // kInitTdRefillSeconds and three times its sigma (at most kMaxInitTdRefills times per initialization); true when
  // it did.
  bool refillForTd(double td_correction, double sigma, InitAttempt* a);
  static constexpr double kInitTdRefillSeconds = 1e-3;
  static constexpr int kMaxInitTdRefills = 2;
  // Triangulation, local BA and failure check of a tracking update; false after a reset.
  bool update(int idx, const vins_core::FeatureFrame& frame, const std::vector<vins_core::ImuSample>& imu);
  void triangulate(int idx);    // eq. 15, timed
  void optimize(int idx);       // local BA (eq. 18) and outlier removal, timed
  std::string failureReason(int idx) const;  // empty when the update looks sane
  void slideWindow(bool keyframe, bool tracking);
  void markStandstill(int idx, const vins_core::FeatureFrame& frame, const std::vector<vins_core::ImuSample>& imu);
  void clearWindow();
  // imu: the samples of the frame that failed (carry the anchor up to its stamp).
  void reset(int64_t stamp_ns, const std::string& reason, const std::vector<vins_core::ImuSample>& imu);
  void finishTiming(const vins_core::Stopwatch& sw_total);
  // Camera stamp jumped back or past max_stamp_jump (vins_core/stamp_jump.h), or the IMU was out: window, IMU
  // interval and anchor cleared, event `event`.
  void restart(int64_t stamp_ns, const std::string& event, const std::string& reason);

  EstimatorConfig cfg_;
  Eigen::Vector3d g_w_;
  FeatureManager fm_;
  Initializer initializer_;
  WindowPrior prior_;     // r_M of eq. 18 and the marginalization steps
  LocalBa local_ba_;
  ImuIntervalBuffer imu_;
  ResetAnchor anchor_;
  FeatureGapBridge gap_;
  // Last: its blocks are allocated after the parts' own buffers, as they were before the parts existed (the local
  // BA orders the blocks of a group by address).
  SlidingWindow window_;
  EventLog events_;
  StandstillDetector standstill_;
  StandstillWindow still_window_;  // read by local_ba_ and prior_
  InitialBiasPrior bias_prior_;     // read by local_ba_ and prior_

  int64_t last_stamp_ = INT64_MIN;  // camera stamp of the last accepted frame (acceptStamp)
  bool newest_keyframe_ = false;
  // optimize(): frame 0's prior from the local BA's solution (marginalize_from_solve), for the slide of the frame
  // stamped solved_prior_stamp_; its cost is in timing_.marginalization_ms, not the local BA's.
  std::shared_ptr<MarginalizationInfo> solved_prior_;
  int64_t solved_prior_stamp_ = INT64_MIN;
  int solved_marginalizations_ = 0;
  bool gap_just_closed_ = false;  // this frame ended a bridged gap (its long interval has its event already)
  EstimatorStatus status_ = EstimatorStatus::kInitializing;
  bool tracking_ = false;
  int64_t init_first_stamp_ = INT64_MIN;
  bool have_prev_newest_ = false;
  int init_td_refills_ = 0;  // window refills for td since the last initialization (refillForTd)
  NavState prev_state_;
  StateCovariance covariance_;  // of the newest frame after the last solve, in the anchored world frame  // newest state after the last good update (jump check, reset anchor)

  vins_core::BackendTiming timing_;
  std::vector<InitAttempt> init_log_;
  int clock_jumps_ = 0, imu_outage_resets_ = 0;
  int resets_ = 0, dropped_frames_ = 0, keyframes_ = 0, repropagations_ = 0, feature_gaps_ = 0, standstill_frames_ = 0;
  std::string last_reset_reason_;
};

}  // namespace vins_estimator
