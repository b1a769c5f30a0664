// The sliding-window stereo-inertial estimator (paper 2.2, 2.3, 3.1): window of N + 1 frames (eqs. 16-17),
// keyframe choice, eq. 15 triangulation, Ceres local BA of eq. 18 (IMU eq. 20, stereo reprojection eqs. 24-27 with
// the Cauchy loss of eq. 19, marginalization prior r_M), marginalization / frame dropping, stereo initialization,
// failure detection and reset. ROS-free, single-threaded: one processing thread calls processFrame().
#pragma once

#include <array>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include <ceres/loss_function.h>
#include <ceres/manifold.h>

#include "vins_core/feature_frame.h"
#include "vins_core/timing.h"
#include "vins_estimator/estimator_config.h"
#include "vins_estimator/factor_pool.h"
#include "vins_estimator/factors/reprojection_factor.h"
#include "vins_estimator/feature_manager.h"
#include "vins_estimator/imu_preintegration.h"
#include "vins_estimator/init_log.h"
#include "vins_estimator/initializer.h"
#include "vins_estimator/marginalization.h"
#include "vins_estimator/measurement_buffer.h"  // ImuSample
#include "vins_estimator/nav_state.h"
#include "vins_estimator/propagator.h"
#include "vins_estimator/solver_options.h"

namespace vins_estimator {

enum class EstimatorStatus { kInitializing, kTracking, kReset };

// Resets and dropped or suspicious inputs, for events.jsonl.
struct EstimatorEvent {
  int64_t stamp_ns = 0;
  std::string event;   // "reset", "dropped_frame", "imu_gap", "imu_invalid", "imu_short", "init"
  std::string reason;
};

class Estimator {
 public:
  explicit Estimator(const EstimatorConfig& cfg);
  ~Estimator();
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;

  // IMU samples must cover (previous frame stamp, frame stamp]; MeasurementBuffer hands them over (with the first
  // sample past the stamp, used to interpolate to it). Returns kReset for the frame that triggered a reset.
  EstimatorStatus processFrame(const vins_core::FeatureFrame& frame, const std::vector<vins_core::ImuSample>& imu);
  EstimatorStatus status() const { return status_; }
  NavState latestState() const;                    // newest frame of the window (valid when kTracking)
  std::vector<Eigen::Vector3d> landmarks() const;  // world points of the window
  const vins_core::BackendTiming& lastTiming() const { return timing_; }
  const std::vector<InitAttempt>& initLog() const { return init_log_; }
  int resetCount() const { return resets_; }
  std::string lastResetReason() const { return last_reset_reason_; }

  // Additions for the runners and tests.
  std::vector<EstimatorEvent> takeEvents();  // events since the last call
  int droppedFrames() const { return dropped_frames_; }
  int imuGaps() const { return imu_gaps_; }
  int repropagations() const { return repropagations_; }  // preintegrations re-run after a large bias change
  int keyframes() const { return keyframes_; }
  Eigen::Matrix4d extrinsic(int cam) const;  // T_b_c of cam 0 / 1 (estimated when estimate_extrinsic)
  bool hasPrior() const { return prior_ != nullptr; }
  int windowFrames() const { return n_; }
  Eigen::Vector3d gravity() const { return g_w_; }  // W g = [0 0 g]^T (eq. 20)

 private:
  bool integrateImu(const vins_core::FeatureFrame& frame, const std::vector<vins_core::ImuSample>& imu,
                    std::string* invalid_reason);
  void predictNewest(int idx);
  bool tryInitialize(int idx, const vins_core::FeatureFrame& frame);
  void optimize(int idx);      // local BA (eq. 18) and outlier removal, timed
  void solveLocalBa(int idx);  // builds and solves the Ceres problem
  void marginalizeOldest(int idx);
  void marginalizeSecondNewest(int idx);
  // Schur-complements info (eq. 18) and makes it the prior, its kept blocks moved by shift; drops it if unusable.
  void adoptPrior(const std::shared_ptr<MarginalizationInfo>& info, std::unordered_map<long, double*>& shift);
  void slideWindow(bool keyframe, bool tracking);
  void clearWindow();
  // imu: the samples of the frame that failed (carry the anchor up to its stamp).
  void reset(int64_t stamp_ns, const std::string& reason, const std::vector<vins_core::ImuSample>& imu);
  void feedDeadReckoning(const std::vector<vins_core::ImuSample>& imu, int64_t stamp_ns);
  void repropagateIfBiasMoved(int idx);
  WindowPoses windowPoses(int idx) const;
  NavState stateAt(int k) const;
  bool stateFinite(int idx) const;
  void addEvent(int64_t stamp_ns, const std::string& event, const std::string& reason);

  EstimatorConfig cfg_;
  Eigen::Vector3d g_w_;
  FeatureManager fm_;
  Initializer initializer_;
  std::unique_ptr<ceres::Manifold> pose_manifold_;
  std::unique_ptr<ceres::LossFunction> cauchy_;
  SmallGainStop small_gain_stop_;  // callback of the local BA (solver_options.h)
  // Visual factors of the local BA, reused across solves.
  FactorPool<MonoReprojectionFactor> mono_pool_;
  FactorPool<StereoSameFrameFactor> same_pool_;
  FactorPool<StereoPairFactor> pair_pool_;
  // estimate_extrinsic: false: the extrinsics are constants of the visual factors, not parameter blocks.
  FixedExtrinsics fixed_ext_;
  FactorPool<MonoFixedExtFactor> mono_fixed_pool_;
  FactorPool<StereoSameFrameFixedExtFactor> same_fixed_pool_;
  FactorPool<StereoPairFixedExtFactor> pair_fixed_pool_;
  std::vector<Landmark*> ba_landmarks_;  // the local BA's landmarks, id order
  std::vector<double> ba_depths_;        // their inverse depths during the solve (contiguous: see solveLocalBa)

  // Window of N + 1 frames; vectors are sized once so parameter block addresses stay fixed.
  int n_ = 0;  // frames in the window
  std::vector<std::array<double, 7>> pose_;  // p_w_b, q_w_b (x, y, z, w)
  std::vector<std::array<double, 9>> sb_;    // v_w_b, b_a, b_g
  std::vector<int64_t> stamp_;
  std::vector<std::unique_ptr<ImuPreintegration>> pre_;  // pre_[k]: frame k-1 -> k
  std::array<std::array<double, 7>, 2> ext_;             // T_b_c0, T_b_c1

  // Prior of eq. 18 and its parameter blocks (addresses in pose_/sb_/ext_).
  std::shared_ptr<MarginalizationInfo> prior_;
  std::vector<double*> prior_blocks_;

  vins_core::ImuSample last_imu_;  // raw sample at the newest frame's stamp (start of the next interval)
  bool have_last_imu_ = false;
  int64_t last_stamp_ = INT64_MIN;
  bool newest_keyframe_ = false;

  EstimatorStatus status_ = EstimatorStatus::kInitializing;
  bool tracking_ = false;
  int64_t init_first_stamp_ = INT64_MIN;
  bool have_prev_newest_ = false;
  Eigen::Vector3d prev_p_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond prev_q_ = Eigen::Quaterniond::Identity();
  NavState prev_state_;        // newest state after the last good update
  // After a reset the last good state is dead-reckoned with the IMU (for at most kMaxDeadReckonSeconds) and the
  // re-initialized window's first frame is placed on it: the output does not teleport.
  bool have_anchor_ = false;
  ImuPropagator dead_reckon_;
  NavState window_anchor_;      // dead-reckoned state at the first frame of the current window
  bool have_window_anchor_ = false;

  vins_core::BackendTiming timing_;
  std::vector<InitAttempt> init_log_;
  std::vector<EstimatorEvent> events_;
  int resets_ = 0, dropped_frames_ = 0, imu_gaps_ = 0, keyframes_ = 0, repropagations_ = 0;
  std::string last_reset_reason_;
};

}  // namespace vins_estimator
