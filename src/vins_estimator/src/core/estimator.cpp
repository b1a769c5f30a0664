// Sliding-window estimator: IMU interval -> add frame -> (initialize | triangulate, local BA, failure check) ->
// marginalize or drop a frame. Paper 2.2 (eqs. 15-27), 2.3 (eqs. 28-36), 3.1.
#include "vins_estimator/estimator.h"

#include <algorithm>
#include <sstream>

#include "vins_estimator/failure_detector.h"
#include "vins_estimator/gauge_anchor.h"
#include "vins_estimator/keyframe_policy.h"
#include "vins_estimator/time_offset.h"
#include "vins_core/stamp_jump.h"

namespace vins_estimator {

namespace {

using vins_core::ImuSample;
using vins_core::Stopwatch;

FeatureManagerOptions fmOptions(const EstimatorConfig& c) {
  FeatureManagerOptions o;
  o.focal = c.focal();
  o.keyframe_parallax_px = c.keyframe_parallax;
  o.min_tracked_for_keyframe = c.min_tracked_for_keyframe;
  o.checks.min_depth = c.min_depth;
  o.checks.max_depth = c.max_depth;
  o.checks.max_reproj_norm = 3.0 * c.reprojection_sigma_px / c.focal();
  o.outlier_reproj_px = 3.0 * c.reprojection_sigma_px;
  return o;
}

InitializerOptions initOptions(const EstimatorConfig& c) {
  InitializerOptions o;
  o.focal = c.focal();
  o.min_features = c.init_min_features;
  o.g_norm = c.imu.g_norm;
  o.max_gravity_error = c.init_max_gravity_error;
  o.pnp_reproj_px = 2.0 * c.reprojection_sigma_px;
  o.checks.min_depth = c.min_depth;
  o.checks.max_depth = c.max_depth;
  o.checks.max_reproj_norm = 3.0 * c.reprojection_sigma_px / c.focal();
  o.estimate_td = c.estimate_td;
  return o;
}

}  // namespace

Estimator::Estimator(const EstimatorConfig& cfg)
    : cfg_(cfg),
      g_w_(0.0, 0.0, cfg.imu.g_norm),
      fm_(fmOptions(cfg)),
      initializer_(initOptions(cfg)),
      prior_(cfg),
      local_ba_(cfg),
      imu_(cfg.imu),
      anchor_(cfg.imu.g_norm),
      gap_(cfg.imu.g_norm, cfg.max_feature_gap),
      window_(cfg.window_size, cfg.calib),
      standstill_(standstillOptions(cfg)),
      still_window_(cfg.window_size + 1, standstillOptions(cfg)),
      bias_prior_(cfg.init_bias_acc_sigma, cfg.init_bias_gyr_sigma) {
  *window_.timeOffset() = cfg.td;
  local_ba_.setStandstill(&still_window_);
  prior_.setStandstill(&still_window_);
  local_ba_.setBiasPrior(&bias_prior_);
  prior_.setBiasPrior(&bias_prior_);
  clearWindow();
}

Estimator::~Estimator() = default;

NavState Estimator::latestState() const {
  if (gap_.active()) return gap_.state();
  return window_.state(std::max(0, window_.frames() - 1));
}

StateCovariance Estimator::latestCovariance() const {
  if (gap_.active() || !tracking_) return StateCovariance();  // a bridged gap's dead reckoning has none
  return covariance_;
}

std::vector<Eigen::Vector3d> Estimator::landmarks() const {
  std::vector<Eigen::Vector3d> pts;
  const int n = window_.frames();
  if (!tracking_ || n == 0) return pts;
  const WindowPoses w = window_.poses(n - 1);
  for (const auto& kv : fm_.landmarks())
    if (kv.second.triangulated && kv.second.start_frame < n) pts.push_back(fm_.worldPoint(kv.second, w));
  return pts;
}

void Estimator::clearWindow() {
  window_.clear();
  fm_.reset();
  prior_.clear();
  solved_prior_.reset();
  gap_.clear();
  standstill_.clear();
  still_window_.clear();
  bias_prior_.disarm();
  tracking_ = have_prev_newest_ = false;
  init_first_stamp_ = INT64_MIN;
}

void Estimator::reset(int64_t stamp_ns, const std::string& reason, const std::vector<ImuSample>& imu) {
  // Keep the last good state and carry it forward with the IMU until the next initialization is placed on it.
  if (tracking_ && have_prev_newest_) anchor_.start(prev_state_);
  ++resets_;
  last_reset_reason_ = reason;
  events_.add(stamp_ns, "reset", reason);
  clearWindow();
  status_ = EstimatorStatus::kReset;
  anchor_.feed(imu, stamp_ns);
}

void Estimator::restart(int64_t stamp_ns, const std::string& event, const std::string& reason) {
  // Unlike reset(): nothing is carried across, the last state lives on another clock or no IMU spans the hole
  // (no dead-reckoning anchor).
  ++resets_;
  last_reset_reason_ = reason;
  events_.add(stamp_ns, event, reason);
  clearWindow();
  imu_ = ImuIntervalBuffer(cfg_.imu);
  anchor_ = ResetAnchor(cfg_.imu.g_norm);
  status_ = EstimatorStatus::kReset;  // the callers set last_stamp_ (a camera stamp, acceptStamp)
}

void Estimator::finishTiming(const Stopwatch& sw_total) {
  timing_.total_ms = sw_total.wallMs();
  timing_.total_cpu_ms = sw_total.cpuMs();
}

EstimatorStatus Estimator::processFrame(const vins_core::FeatureFrame& camera_frame,
                                        const std::vector<ImuSample>& imu) {
  const Stopwatch sw_total;
  // Re-stamped onto the IMU clock with the current td (camera stamp + td = IMU time), as VINS-Fusion does: the
  // frame's states sit where its image was taken as far as td is known, and its residuals carry only the rest,
  // td - td_k (time_offset.h). The IMU samples reach that time (MeasurementBuffer::setTimeOffsetNs).
  vins_core::FeatureFrame frame = camera_frame;
  frame.stamp_ns += timeOffsetNs();
  timing_ = vins_core::BackendTiming();
  if (!acceptStamp(camera_frame.stamp_ns, frame.stamp_ns)) return status_;
  if (status_ == EstimatorStatus::kReset) status_ = EstimatorStatus::kInitializing;
  if (!tracking_) anchor_.feed(imu, frame.stamp_ns);
  std::vector<ImuSample> interval = imu;
  gap_just_closed_ = false;
  if (tracking_ && handleFeatureGap(frame, &interval)) {
    finishTiming(sw_total);
    return status_;
  }
  if (!takeImu(frame, interval)) return status_;
  if (!tracking_ && tooFewToInitialize(frame)) return status_;

  const int idx = addToWindow(frame);
  markStandstill(idx, frame, interval);
  if (!tracking_) {
    initializeWindow(idx, frame);
  } else if (!update(idx, frame, interval)) {
    finishTiming(sw_total);
    return status_;
  }
  if (tracking_) {
    prev_state_ = window_.state(idx);
    have_prev_newest_ = true;
  }
  if (window_.frames() == cfg_.window_size + 1) {
    const Stopwatch sw_marg;
    slideWindow(newest_keyframe_, tracking_);
    timing_.marginalization_ms += sw_marg.wallMs();  // after the solved prior's share (optimize())
    timing_.marginalization_cpu_ms += sw_marg.cpuMs();
  }
  finishTiming(sw_total);
  return status_;
}

EstimatorStatus Estimator::process(const Measurement& m) {
  if (m.imu_restart && last_stamp_ != INT64_MIN) {
    ++imu_outage_resets_;
    restart(m.frame.stamp_ns + timeOffsetNs(), "reset", "IMU outage: no IMU over the hole, window restarted");
    last_stamp_ = INT64_MIN;  // this frame opens the new window
    const EstimatorStatus st = processFrame(m.frame, m.imu);
    return st == EstimatorStatus::kTracking ? st : EstimatorStatus::kReset;  // the runners drop their output state
  }
  return processFrame(m.frame, m.imu);
}

// Order, duplicates and clock jumps by the camera stamps: the re-stamped time (stamp + td_k) moves with td between
// two arrivals, so a duplicate frame after a td update would pass as a new one. Events on the IMU clock.
bool Estimator::acceptStamp(int64_t camera_ns, int64_t stamp_ns) {
  const int64_t prev = last_stamp_ == INT64_MIN ? -1 : last_stamp_;
  if (vins_core::classifyStampJump(prev, camera_ns, cfg_.max_stamp_jump) != vins_core::StampJump::kNone) {
    ++clock_jumps_;
    restart(stamp_ns, "clock_jump", vins_core::describeStampJump(last_stamp_, camera_ns, cfg_.max_stamp_jump));
    last_stamp_ = camera_ns;
    return true;
  }
  if (camera_ns <= last_stamp_) {
    ++dropped_frames_;
    events_.add(stamp_ns, "dropped_frame", camera_ns == last_stamp_ ? "duplicate stamp" : "out of order");
    return false;
  }
  last_stamp_ = camera_ns;
  return true;
}

bool Estimator::handleFeatureGap(const vins_core::FeatureFrame& frame, std::vector<ImuSample>* imu) {
  const int newest = window_.frames() - 1;
  const int usable = fm_.usableIn(frame, newest);
  if (usable >= cfg_.min_tracked_features) {
    if (!gap_.active()) return false;
    std::ostringstream s;
    s << "features back after " << (frame.stamp_ns - window_.stamp(newest)) * 1e-9 << " s (" << gap_.frames()
      << " frames bridged by the IMU)";
    events_.add(frame.stamp_ns, "feature_gap_end", s.str());
    ++feature_gaps_;
    *imu = gap_.close(*imu);
    gap_just_closed_ = true;
    return false;
  }
  bool started = false;
  if (gap_.bridge(window_.state(newest), frame.stamp_ns, *imu, &started)) {
    if (started) {
      std::ostringstream s;
      s << "too few usable features (" << usable << " < " << cfg_.min_tracked_features
        << "); state carried by the IMU for up to " << cfg_.max_feature_gap << " s";
      events_.add(frame.stamp_ns, "feature_gap", s.str());
    }
    return true;
  }
  std::ostringstream s;
  s << "no usable features for " << (frame.stamp_ns - window_.stamp(newest)) * 1e-9 << " s (> max_feature_gap "
    << cfg_.max_feature_gap << " s)";
  const std::vector<ImuSample> since_newest = gap_.close(*imu);  // reset() clears the bridge
  reset(frame.stamp_ns, s.str(), since_newest);
  return true;
}

bool Estimator::takeImu(const vins_core::FeatureFrame& frame, const std::vector<ImuSample>& imu) {
  std::string imu_problem;
  if (integrateImu(frame, imu, &imu_problem)) return true;
  if (tracking_) {
    reset(frame.stamp_ns, imu_problem, imu);
  } else {
    events_.add(frame.stamp_ns, "imu_invalid", imu_problem + "; initialization window restarted");
    clearWindow();
  }
  // Only a finite starting sample lets this frame open the new window.
  if (imu_problem.rfind("non-finite", 0) == 0) imu_.dropStart();
  if (!imu_.hasStart()) return false;
  window_.pre(0).reset();
  return true;
}

// Preintegrates (previous frame, frame] into the window's newest interval (eqs. 21-23).
bool Estimator::integrateImu(const vins_core::FeatureFrame& frame, const std::vector<ImuSample>& imu,
                             std::string* invalid_reason) {
  const int n = window_.frames();
  if (n == 0 || !imu_.hasStart()) return imu_.open(frame.stamp_ns, imu, invalid_reason);
  const double* sb = window_.speedBias(n - 1);
  const Eigen::Map<const Eigen::Vector3d> ba(sb + 3), bg(sb + 6);
  // While tracking, a frame interval up to the feature-gap limit is bridged (frames missing: camera outage).
  const double max_interval =
      tracking_ ? std::max(ImuIntervalBuffer::kMaxIntervalSeconds, cfg_.max_feature_gap) : ImuIntervalBuffer::kMaxIntervalSeconds;
  const double interval = (frame.stamp_ns - imu_.startStamp()) * 1e-9;
  auto pre = imu_.integrate(frame.stamp_ns, imu, ba, bg, &events_, invalid_reason, max_interval);
  if (!pre) return false;
  if (interval > ImuIntervalBuffer::kMaxIntervalSeconds && window_.frames() > 0 &&
      frame.stamp_ns - window_.stamp(n - 1) > static_cast<int64_t>(1e9 * ImuIntervalBuffer::kMaxIntervalSeconds) &&
      !gap_just_closed_) {
    std::ostringstream s;
    s << "frame interval of " << interval << " s bridged by the IMU";
    events_.add(frame.stamp_ns, "feature_gap_end", s.str());
    ++feature_gaps_;
  }
  window_.pre(n) = std::move(pre);
  return true;
}

bool Estimator::tooFewToInitialize(const vins_core::FeatureFrame& frame) {
  if (static_cast<int>(frame.features.size()) >= cfg_.init_min_features) return false;
  // Too few features to initialize from: a window holding this frame could never start, so restart filling.
  InitAttempt a;
  a.stamp_ns = frame.stamp_ns;
  a.t_since_first_s = init_first_stamp_ == INT64_MIN ? 0.0 : (frame.stamp_ns - init_first_stamp_) * 1e-9;
  a.result = InitResult::kWaiting;
  a.num_features = static_cast<int>(frame.features.size());
  std::ostringstream s;
  s << "too few features in the frame (" << frame.features.size() << " < " << cfg_.init_min_features
    << "); window restarted";
  a.reason = s.str();
  init_log_.push_back(a);
  const int64_t first = init_first_stamp_;
  clearWindow();
  init_first_stamp_ = first;
  return true;
}

int Estimator::addToWindow(const vins_core::FeatureFrame& frame) {
  const int idx = window_.frames();
  window_.setStamp(idx, frame.stamp_ns);
  window_.setGyro(idx, imu_.startSample().gyr);  // takeImu() left the start at this stamp
  window_.setFrameTd(idx, window_.td());
  if (idx == 0) {
    window_.pre(0).reset();
    if (init_first_stamp_ == INT64_MIN) init_first_stamp_ = frame.stamp_ns;
    anchor_.openWindow();
  }
  if (idx > 0) window_.predict(idx, g_w_);
  window_.setFrames(idx + 1);
  newest_keyframe_ = fm_.addFrame(idx, frame) || keyframeForcedByInterval(window_, idx, cfg_.keyframe_max_interval);
  timing_.keyframe = newest_keyframe_;
  if (newest_keyframe_) ++keyframes_;
  return idx;
}

void Estimator::initializeWindow(int idx, const vins_core::FeatureFrame& frame) {
  if (!tryInitialize(idx, frame)) return;
  tracking_ = true;
  status_ = EstimatorStatus::kTracking;
  fm_.clearDepths();
  triangulate(idx);
  optimize(idx);
  have_prev_newest_ = false;  // no jump check against the pre-reset trajectory
}

bool Estimator::update(int idx, const vins_core::FeatureFrame& frame, const std::vector<ImuSample>& imu) {
  triangulate(idx);
  const int tracked = fm_.trackedIn(idx);
  if (tracked < cfg_.min_tracked_features) {
    std::ostringstream s;
    s << "too few tracked features before the solve (" << tracked << " triangulated in the newest frame < "
      << cfg_.min_tracked_features << ")";
    reset(frame.stamp_ns, s.str(), imu);
    return false;
  }
  optimize(idx);
  const std::string why = failureReason(idx);
  if (why.empty()) return true;
  reset(frame.stamp_ns, why, imu);
  return false;
}

std::string Estimator::failureReason(int idx) const {
  FailureCheckInput in;
  in.tracked = fm_.trackedIn(idx);
  in.state_finite = window_.finite(idx);
  const NavState s = window_.state(idx);
  in.b_a = s.b_a;
  in.b_g = s.b_g;
  in.has_previous = have_prev_newest_;
  in.p_prev = prev_state_.p;
  in.q_prev = prev_state_.q;
  in.p_now = s.p;
  in.q_now = s.q;
  return detectFailure(in, cfg_);
}

bool Estimator::tryInitialize(int idx, const vins_core::FeatureFrame& frame) {
  InitAttempt a;
  a.stamp_ns = frame.stamp_ns;
  a.t_since_first_s = (frame.stamp_ns - init_first_stamp_) * 1e-9;
  a.num_features = static_cast<int>(frame.features.size());
  a.parallax_px = fm_.lastParallaxPx();
  if (idx < cfg_.window_size) {
    std::ostringstream s;
    s << "window filling (" << idx + 1 << "/" << cfg_.window_size + 1 << " frames)";
    a.result = InitResult::kWaiting;
    a.reason = s.str();
    init_log_.push_back(a);
    return false;
  }
  std::vector<ImuPreintegration*> pre(idx + 1, nullptr);
  for (int k = 1; k <= idx; ++k) pre[k] = window_.pre(k).get();
  const WindowPoses ext = window_.poses(0);
  InitSolution sol;
  const bool ok = initializer_.initialize(fm_, idx, pre, ext.R_b_c, ext.p_b_c, &sol, &a);
  const bool refilled = ok && refillForTd(sol.td_correction, sol.td_correction_sigma, &a);
  init_log_.push_back(a);
  if (!ok || refilled) return false;
  // After a reset the new world is placed so that the window's first frame sits on the dead-reckoned last good
  // state (reset_anchor.h); the trajectory stays continuous.
  Eigen::Matrix3d R_anchor;
  Eigen::Vector3d t_anchor;
  anchor_.place(sol.R_w_b[0], sol.p_w_b[0], &R_anchor, &t_anchor);
  for (int k = 0; k <= idx; ++k) {
    setPose(window_.pose(k), R_anchor * sol.p_w_b[k] + t_anchor, Eigen::Quaterniond(R_anchor * sol.R_w_b[k]));
    double* sb = window_.speedBias(k);
    Eigen::Map<Eigen::Vector3d> v(sb), b_a(sb + 3), b_g(sb + 6);
    v = R_anchor * sol.v_w_b[k];
    b_a = sol.b_a;
    b_g = sol.b_g;
  }
  init_td_refills_ = 0;
  events_.add(frame.stamp_ns, "init", a.reason);
  return true;
}

// A wrong td at start shows in the initializer's rotations (Initializer::solveGyroBiasTd). Started with it, the local
// BA would hold the whole offset in the first-order shifts of every window frame (time_offset.h), and its td would
// stay biased until those frames leave (rendered fast flight, td 15 ms: 13.0 ms after the first solve). Instead td
// takes the correction and the window refills with frames stamped at it, whose shifts are then small.
bool Estimator::refillForTd(double td_correction, double sigma, InitAttempt* a) {
  const double size = std::abs(td_correction);
  if (!cfg_.estimate_td || !(size > kInitTdRefillSeconds) || !(size > 3.0 * sigma) ||
      init_td_refills_ >= kMaxInitTdRefills)
    return false;
  ++init_td_refills_;
  double* td = window_.timeOffset();
  const double before = *td;
  *td = std::clamp(before + td_correction, -EstimatorConfig::kMaxTimeOffset, EstimatorConfig::kMaxTimeOffset);
  std::ostringstream s;
  s << "td " << before * 1e3 << " -> " << *td * 1e3 << " ms (+-" << sigma * 1e3
    << ") from the window's rotations; window refilled at it";
  a->result = InitResult::kWaiting;
  a->reason = s.str();
  events_.add(a->stamp_ns, "init_td", s.str());
  const int64_t first = init_first_stamp_;
  clearWindow();
  init_first_stamp_ = first;
  return true;
}

void Estimator::triangulate(int idx) {
  const Stopwatch sw;
  fm_.triangulate(window_.poses(idx));
  timing_.triangulation_ms = sw.wallMs();
  timing_.triangulation_cpu_ms = sw.cpuMs();
}

// Local BA of eq. 18 over the window.
void Estimator::optimize(int idx) {
  const Stopwatch sw;
  repropagations_ += window_.repropagateIfBiasMoved(idx);
  const Eigen::Vector3d p0_before = Eigen::Map<const Eigen::Vector3d>(window_.pose(0));
  const Eigen::Quaterniond q0_before = Eigen::Map<const Eigen::Quaterniond>(window_.pose(0) + 3);
  const bool free_gauge = prior_.usable();  // without a prior the local BA holds the oldest pose constant
  // No prior (just initialized, or dropped): the oldest frame's biases as they stand are the initial belief.
  if (free_gauge) {
    bias_prior_.disarm();
  } else if (!bias_prior_.armed()) {
    bias_prior_.arm(window_.speedBias(0));
  }
  // A keyframe in a full window slides frame 0 into the prior after this solve: prepared from the solve itself.
  // Not under the full-pose anchor: its move turns roll and pitch too, which the IMU factors (gravity) are not
  // invariant to, so a prior linearized before the move no longer fits the window after it (V1_01 with the real
  // IMU: 17-18 resets in 30 s, against none with the prior linearized after the move).
  const bool marginalize_oldest = cfg_.marginalize_from_solve &&
                                  cfg_.gauge_anchor != EstimatorConfig::GaugeAnchor::kFullPose && newest_keyframe_ &&
                                  idx == cfg_.window_size;
  local_ba_.solve(window_, idx, fm_, prior_, newest_keyframe_, g_w_, &timing_, marginalize_oldest);
  solved_prior_ = local_ba_.takeSolvedPrior();
  solved_prior_stamp_ = window_.stamp(idx);
  const Eigen::Vector3d p0_solved = Eigen::Map<const Eigen::Vector3d>(window_.pose(0));
  const Eigen::Matrix3d dR =
      free_gauge ? anchorGauge(window_, idx, p0_before, q0_before, cfg_.gauge_anchor) : Eigen::Matrix3d::Identity();
  if (solved_prior_ && free_gauge && cfg_.gauge_anchor != EstimatorConfig::GaugeAnchor::kNone) {
    std::vector<const double*> poses, speed_biases;
    for (int k = 0; k <= idx; ++k) poses.push_back(window_.pose(k)), speed_biases.push_back(window_.speedBias(k));
    solved_prior_->moveGauge(dR, p0_solved, p0_before, poses, speed_biases);
  }
  covariance_ = local_ba_.newestCovariance().rotated(dR);
  covariance_.anchor_stamp_ns = window_.stamp(0);
  covariance_.anchor_p = Eigen::Map<const Eigen::Vector3d>(window_.pose(0));
  covariance_.anchor_q = Eigen::Map<const Eigen::Quaterniond>(window_.pose(0) + 3);
  // Outliers by reprojection error after each solve (part of the module's time, as is the Problem's teardown).
  fm_.removeInvalidDepths();
  // With a time offset, on the observations shifted as the local BA saw them (feature_manager.h).
  ObservationShift shift;
  ImageMotion motion;
  if (cfg_.estimate_td) {
    motion.update(window_, idx);
    shift = [&motion, td = window_.td()](const Landmark& lm, size_t o) { return motion.shift(lm, o, td); };
  }
  fm_.removeOutliers(window_.poses(idx), shift);
  timing_.local_ba_ms = sw.wallMs() - timing_.marginalization_ms;
  timing_.local_ba_cpu_ms = sw.cpuMs() - timing_.marginalization_cpu_ms;
}

void Estimator::slideWindow(bool keyframe, bool tracking) {
  const int idx = window_.frames() - 1;  // == window_size
  if (keyframe) {
    if (tracking && solved_prior_ && solved_prior_stamp_ == window_.stamp(idx)) {
      prior_.adoptSolved(solved_prior_, window_, idx);
      ++solved_marginalizations_;
    } else if (tracking) {
      prior_.marginalizeOldest(window_, idx, fm_, g_w_);
    }
    solved_prior_.reset();
    const WindowPoses before = window_.poses(idx);
    window_.dropOldest();
    still_window_.dropOldest(idx + 1);
    fm_.removeOldest(tracking ? &before : nullptr);
  } else {
    if (tracking) prior_.marginalizeSecondNewest(window_, idx);
    window_.dropSecondNewest();
    still_window_.dropSecondNewest(idx + 1);
    fm_.removeFrame(idx - 1);
  }
}

// Zero-velocity update while the body stands still (standstill.h); transitions go to the event log.
void Estimator::markStandstill(int idx, const vins_core::FeatureFrame& frame, const std::vector<ImuSample>& imu) {
  const bool can = tracking_ && idx > 0 && window_.pre(idx);
  const bool was = standstill_.active();
  const bool still = standstill_.update(frame, imu, window_.state(std::max(0, idx - 1)), can);
  still_window_.set(idx, still, can ? window_.pre(idx)->sum_dt : 0.0);
  if (still) ++standstill_frames_;
  if (still != was && can) {
    std::ostringstream s;
    s << "feature disparity " << standstill_.lastDisparityPx() << " px";
    events_.add(frame.stamp_ns, still ? "standstill" : "standstill_end", s.str());
  }
}

}  // namespace vins_estimator
