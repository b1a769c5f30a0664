// Sliding-window estimator: IMU interval -> add frame -> (initialize | triangulate, local BA, failure check) ->
// marginalize or drop a frame. Paper 2.2 (eqs. 15-27), 2.3 (eqs. 28-36), 3.1.
#include "vins_estimator/estimator.h"

#include <ceres/ceres.h>

#include <cmath>
#include <sstream>
#include <unordered_map>

#include "vins_estimator/factors/imu_factor.h"
#include "vins_estimator/factors/pose_manifold.h"
#include "vins_estimator/factors/reprojection_factor.h"
#include "vins_estimator/failure_detector.h"
#include "vins_estimator/math_utils.h"
#include "vins_estimator/solver_options.h"
#include "vins_core/stopwatch.h"

namespace vins_estimator {

namespace {

using vins_core::Stopwatch;
using vins_core::threadCpuMs;

// Gaps longer than this make the preintegration meaningless: the window is restarted.
constexpr double kMaxImuIntervalSeconds = 0.5;
// Repropagate a preintegration when the estimated bias has moved this far from its linearization point.
constexpr double kRepropagateBa = 0.1, kRepropagateBg = 0.01;
// IMU dead reckoning of the last good state after a reset: position error grows with t^2, so not for long.
constexpr double kMaxDeadReckonSeconds = 3.0;

bool finiteSample(const vins_core::ImuSample& s) { return s.acc.allFinite() && s.gyr.allFinite(); }

void setPose(std::array<double, 7>& b, const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  Eigen::Map<Eigen::Vector3d>(b.data()) = p;
  Eigen::Map<Eigen::Quaterniond>(b.data() + 3) = q.normalized();
}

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
  return o;
}

// Linearize and Schur-complement; false if there was nothing to drop or the result is not usable.
bool finishMarginalization(MarginalizationInfo* info) {
  try {
    info->preMarginalize();
    info->marginalize();
  } catch (const std::exception&) {
    return false;
  }
  return info->valid;
}

}  // namespace

Estimator::Estimator(const EstimatorConfig& cfg)
    : cfg_(cfg),
      g_w_(0.0, 0.0, cfg.imu.g_norm),
      fm_(fmOptions(cfg)),
      initializer_(initOptions(cfg)),
      pose_manifold_(makePoseManifold()),
      cauchy_(new ceres::CauchyLoss(cfg.cauchy_scale)),
      small_gain_stop_(cfg.ba_small_gain),
      dead_reckon_(Eigen::Vector3d(0.0, 0.0, cfg.imu.g_norm)) {
  const int frames = cfg_.window_size + 1;
  pose_.resize(frames);
  sb_.resize(frames);
  stamp_.assign(frames, 0);
  pre_.resize(frames);
  for (int c = 0; c < 2; ++c) {
    const vins_core::CameraCalib& cam = c == 0 ? cfg_.calib.cam0 : cfg_.calib.cam1;
    setPose(ext_[c], cam.p_b_c(), Eigen::Quaterniond(cam.R_b_c()));
  }
  clearWindow();
}

Estimator::~Estimator() = default;

void Estimator::addEvent(int64_t stamp_ns, const std::string& event, const std::string& reason) {
  events_.push_back({stamp_ns, event, reason});
}

std::vector<EstimatorEvent> Estimator::takeEvents() {
  std::vector<EstimatorEvent> out;
  out.swap(events_);
  return out;
}

Eigen::Matrix4d Estimator::extrinsic(int cam) const {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = Eigen::Map<const Eigen::Quaterniond>(ext_[cam].data() + 3).toRotationMatrix();
  T.topRightCorner<3, 1>() = Eigen::Map<const Eigen::Vector3d>(ext_[cam].data());
  return T;
}

NavState Estimator::stateAt(int k) const {
  NavState s;
  s.t_ns = stamp_[k];
  s.p = Eigen::Map<const Eigen::Vector3d>(pose_[k].data());
  s.q = Eigen::Map<const Eigen::Quaterniond>(pose_[k].data() + 3);
  s.v = Eigen::Map<const Eigen::Vector3d>(sb_[k].data());
  s.b_a = Eigen::Map<const Eigen::Vector3d>(sb_[k].data() + 3);
  s.b_g = Eigen::Map<const Eigen::Vector3d>(sb_[k].data() + 6);
  return s;
}

NavState Estimator::latestState() const { return stateAt(std::max(0, n_ - 1)); }

WindowPoses Estimator::windowPoses(int idx) const {
  WindowPoses w;
  for (int k = 0; k <= idx; ++k) {
    w.p.push_back(Eigen::Map<const Eigen::Vector3d>(pose_[k].data()));
    w.R.push_back(Eigen::Map<const Eigen::Quaterniond>(pose_[k].data() + 3).toRotationMatrix());
  }
  for (int c = 0; c < 2; ++c) {
    const Eigen::Matrix4d T = extrinsic(c);
    w.R_b_c[c] = T.topLeftCorner<3, 3>();
    w.p_b_c[c] = T.topRightCorner<3, 1>();
  }
  return w;
}

std::vector<Eigen::Vector3d> Estimator::landmarks() const {
  std::vector<Eigen::Vector3d> pts;
  if (!tracking_ || n_ == 0) return pts;
  const WindowPoses w = windowPoses(n_ - 1);
  for (const auto& kv : fm_.landmarks())
    if (kv.second.triangulated && kv.second.start_frame < n_) pts.push_back(fm_.worldPoint(kv.second, w));
  return pts;
}

bool Estimator::stateFinite(int idx) const {
  for (int k = 0; k <= idx; ++k) {
    for (double v : pose_[k])
      if (!std::isfinite(v)) return false;
    for (double v : sb_[k])
      if (!std::isfinite(v)) return false;
  }
  return true;
}

void Estimator::clearWindow() {
  n_ = 0;
  for (auto& p : pre_) p.reset();
  for (auto& p : pose_) setPose(p, Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity());
  for (auto& s : sb_) s.fill(0.0);
  fm_.reset();
  prior_.reset();
  prior_blocks_.clear();
  tracking_ = false;
  have_prev_newest_ = false;
  init_first_stamp_ = INT64_MIN;
}

void Estimator::reset(int64_t stamp_ns, const std::string& reason, const std::vector<vins_core::ImuSample>& imu) {
  // Keep the last good state and carry it forward with the IMU until the next initialization is placed on it.
  if (tracking_ && have_prev_newest_) {
    have_anchor_ = true;
    dead_reckon_.clear();
    dead_reckon_.reset(prev_state_);
  }
  ++resets_;
  last_reset_reason_ = reason;
  addEvent(stamp_ns, "reset", reason);
  clearWindow();
  status_ = EstimatorStatus::kReset;
  feedDeadReckoning(imu, stamp_ns);
}

void Estimator::feedDeadReckoning(const std::vector<vins_core::ImuSample>& imu, int64_t stamp_ns) {
  if (!have_anchor_ || !dead_reckon_.initialized()) return;
  for (const auto& s : imu) {
    if (s.t_ns > stamp_ns) break;  // the sample past the stamp comes again with the next frame
    if (s.t_ns <= dead_reckon_.state().t_ns) continue;
    if ((s.t_ns - prev_state_.t_ns) * 1e-9 > kMaxDeadReckonSeconds) break;
    dead_reckon_.addImu(s.t_ns, s.acc, s.gyr);  // non-finite samples are skipped (bridged) by the propagator
  }
}

// Preintegrates (previous frame, frame] into pre_[n_] (eqs. 21-23); interpolates the last sample to the stamp.
// Returns false (with the reason) when the interval cannot be integrated: non-finite samples or a long gap.
bool Estimator::integrateImu(const vins_core::FeatureFrame& frame, const std::vector<vins_core::ImuSample>& imu,
                             std::string* invalid_reason) {
  const int64_t t1 = frame.stamp_ns;
  bool non_finite = false;
  for (const auto& s : imu)
    if (!finiteSample(s)) non_finite = true;
  // The sample at the stamp: interpolated between the samples around it, or the nearest finite one.
  auto sampleAtStamp = [&](vins_core::ImuSample* out) {
    const vins_core::ImuSample* before = nullptr;
    const vins_core::ImuSample* after = nullptr;
    for (const auto& s : imu) {
      if (!finiteSample(s)) continue;
      if (s.t_ns <= t1) before = &s;
      if (s.t_ns >= t1 && !after) after = &s;
    }
    if (!before && !after) return false;
    if (before && after && after->t_ns > before->t_ns) {
      const double w = double(t1 - before->t_ns) / double(after->t_ns - before->t_ns);
      out->acc = (1 - w) * before->acc + w * after->acc;
      out->gyr = (1 - w) * before->gyr + w * after->gyr;
    } else {
      const vins_core::ImuSample* s = before ? before : after;
      out->acc = s->acc;
      out->gyr = s->gyr;
    }
    out->t_ns = t1;
    return true;
  };

  if (n_ == 0 || !have_last_imu_) {
    // First frame of a window: nothing to integrate, only the interval's starting sample.
    vins_core::ImuSample s;
    if (sampleAtStamp(&s)) {
      last_imu_ = s;
      have_last_imu_ = true;
    }
    if (non_finite) {
      *invalid_reason = "non-finite IMU sample";
      return false;
    }
    if (!have_last_imu_) {
      *invalid_reason = "no IMU sample for the first frame";
      return false;
    }
    return true;
  }
  if (non_finite) {
    vins_core::ImuSample s;
    if (sampleAtStamp(&s)) last_imu_ = s;
    *invalid_reason = "non-finite IMU sample";
    return false;
  }
  const double interval = (t1 - last_imu_.t_ns) * 1e-9;
  if (interval > kMaxImuIntervalSeconds) {
    std::ostringstream s;
    s << "IMU interval of " << interval << " s between frames";
    vins_core::ImuSample st;
    if (sampleAtStamp(&st)) last_imu_ = st;
    *invalid_reason = s.str();
    return false;
  }
  const Eigen::Map<const Eigen::Vector3d> ba(sb_[n_ - 1].data() + 3), bg(sb_[n_ - 1].data() + 6);
  auto pre = std::make_unique<ImuPreintegration>(last_imu_.acc, last_imu_.gyr, ba, bg, cfg_.imu);
  vins_core::ImuSample prev = last_imu_;
  double max_dt = 0.0;
  for (const auto& s : imu) {
    if (s.t_ns <= prev.t_ns) continue;
    if (s.t_ns <= t1) {
      const double dt = (s.t_ns - prev.t_ns) * 1e-9;
      max_dt = std::max(max_dt, dt);
      pre->push(dt, s.acc, s.gyr);
      prev = s;
    } else {
      // First sample past the stamp: interpolate to the stamp, integrate up to it only.
      const double w = double(t1 - prev.t_ns) / double(s.t_ns - prev.t_ns);
      vins_core::ImuSample m;
      m.t_ns = t1;
      m.acc = (1 - w) * prev.acc + w * s.acc;
      m.gyr = (1 - w) * prev.gyr + w * s.gyr;
      if (t1 > prev.t_ns) {
        max_dt = std::max(max_dt, (t1 - prev.t_ns) * 1e-9);
        pre->push((t1 - prev.t_ns) * 1e-9, m.acc, m.gyr);
      }
      prev = m;
      break;
    }
  }
  if (prev.t_ns < t1) {
    // IMU stream behind the frame: hold the last sample to the stamp and say so.
    max_dt = std::max(max_dt, (t1 - prev.t_ns) * 1e-9);
    pre->push((t1 - prev.t_ns) * 1e-9, prev.acc, prev.gyr);
    addEvent(t1, "imu_short", "IMU samples end before the frame stamp; last sample held");
    prev.t_ns = t1;
  }
  if (pre->has_gap || max_dt > ImuPreintegration::kMaxGapSeconds) {
    ++imu_gaps_;
    std::ostringstream s;
    s << "IMU gap of " << max_dt * 1e3 << " ms (> 50 ms) integrated";
    addEvent(t1, "imu_gap", s.str());
  }
  last_imu_ = prev;
  pre_[n_] = std::move(pre);
  return true;
}

// Initial guess of the new frame by IMU dead reckoning from the previous one (eqs. 21-23 inverted).
void Estimator::predictNewest(int idx) {
  const NavState s = stateAt(idx - 1);
  const ImuPreintegration& p = *pre_[idx];
  const double T = p.sum_dt;
  const Eigen::Matrix3d R = s.q.toRotationMatrix();
  const Eigen::Vector3d pj = s.p + s.v * T - 0.5 * g_w_ * T * T + R * p.delta_p;
  const Eigen::Vector3d vj = s.v - g_w_ * T + R * p.delta_v;
  setPose(pose_[idx], pj, s.q * p.delta_q);
  sb_[idx] = sb_[idx - 1];
  Eigen::Map<Eigen::Vector3d>(sb_[idx].data()) = vj;
}

EstimatorStatus Estimator::processFrame(const vins_core::FeatureFrame& frame,
                                        const std::vector<vins_core::ImuSample>& imu) {
  const Stopwatch sw_total;
  timing_ = vins_core::BackendTiming();
  if (frame.stamp_ns <= last_stamp_) {
    ++dropped_frames_;
    addEvent(frame.stamp_ns, "dropped_frame", frame.stamp_ns == last_stamp_ ? "duplicate stamp" : "out of order");
    return status_;
  }
  last_stamp_ = frame.stamp_ns;
  if (status_ == EstimatorStatus::kReset) status_ = EstimatorStatus::kInitializing;
  if (!tracking_) feedDeadReckoning(imu, frame.stamp_ns);

  std::string imu_problem;
  if (!integrateImu(frame, imu, &imu_problem)) {
    if (tracking_) {
      reset(frame.stamp_ns, imu_problem, imu);
    } else {
      addEvent(frame.stamp_ns, "imu_invalid", imu_problem + "; initialization window restarted");
      clearWindow();
    }
    // Only a finite starting sample lets this frame open the new window.
    if (imu_problem.rfind("non-finite", 0) == 0) have_last_imu_ = false;
    if (!have_last_imu_) return status_;
    pre_[0].reset();
  }

  if (!tracking_ && static_cast<int>(frame.features.size()) < cfg_.init_min_features) {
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
    return status_;
  }

  const int idx = n_;
  stamp_[idx] = frame.stamp_ns;
  if (idx == 0) {
    pre_[0].reset();
    if (init_first_stamp_ == INT64_MIN) init_first_stamp_ = frame.stamp_ns;
    have_window_anchor_ = have_anchor_ && dead_reckon_.initialized();
    if (have_window_anchor_) window_anchor_ = dead_reckon_.state();
  }
  if (idx > 0) predictNewest(idx);
  n_ = idx + 1;
  newest_keyframe_ = fm_.addFrame(idx, frame);
  timing_.keyframe = newest_keyframe_;
  if (newest_keyframe_) ++keyframes_;

  if (!tracking_) {
    if (tryInitialize(idx, frame)) {
      tracking_ = true;
      status_ = EstimatorStatus::kTracking;
      const Stopwatch sw_tri;
      fm_.clearDepths();
      fm_.triangulate(windowPoses(idx));
      timing_.triangulation_ms = sw_tri.wallMs();
      timing_.triangulation_cpu_ms = sw_tri.cpuMs();
      optimize(idx);
      have_prev_newest_ = false;  // no jump check against the pre-reset trajectory
    }
  } else {
    const Stopwatch sw_tri;
    fm_.triangulate(windowPoses(idx));
    timing_.triangulation_ms = sw_tri.wallMs();
    timing_.triangulation_cpu_ms = sw_tri.cpuMs();
    const int tracked = fm_.trackedIn(idx);
    if (tracked < cfg_.min_tracked_features) {
      std::ostringstream s;
      s << "too few tracked features (" << tracked << " < " << cfg_.min_tracked_features << ")";
      reset(frame.stamp_ns, s.str(), imu);
      timing_.total_ms = sw_total.wallMs();
      timing_.total_cpu_ms = sw_total.cpuMs();
      return status_;
    }
    optimize(idx);
    FailureCheckInput in;
    in.tracked = fm_.trackedIn(idx);
    in.state_finite = stateFinite(idx);
    const NavState s = stateAt(idx);
    in.b_a = s.b_a;
    in.b_g = s.b_g;
    in.has_previous = have_prev_newest_;
    in.p_prev = prev_p_;
    in.q_prev = prev_q_;
    in.p_now = s.p;
    in.q_now = s.q;
    const std::string why = detectFailure(in, cfg_);
    if (!why.empty()) {
      reset(frame.stamp_ns, why, imu);
      timing_.total_ms = sw_total.wallMs();
      timing_.total_cpu_ms = sw_total.cpuMs();
      return status_;
    }
  }
  if (tracking_) {
    const NavState s = stateAt(idx);
    prev_p_ = s.p;
    prev_q_ = s.q;
    prev_state_ = s;
    have_prev_newest_ = true;
  }

  if (n_ == cfg_.window_size + 1) {
    const Stopwatch sw_marg;
    slideWindow(newest_keyframe_, tracking_);
    timing_.marginalization_ms = sw_marg.wallMs();
    timing_.marginalization_cpu_ms = sw_marg.cpuMs();
  }
  timing_.total_ms = sw_total.wallMs();
  timing_.total_cpu_ms = sw_total.cpuMs();
  return status_;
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
  for (int k = 1; k <= idx; ++k) pre[k] = pre_[k].get();
  const WindowPoses ext = windowPoses(0);
  InitSolution sol;
  const bool ok = initializer_.initialize(fm_, idx, pre, ext.R_b_c, ext.p_b_c, &sol, &a);
  init_log_.push_back(a);
  if (!ok) return false;

  // Re-anchor after a reset: rotate (yaw only: gravity fixes roll and pitch) and translate the new world so the
  // window's first frame sits on the last good state dead-reckoned to its stamp; the trajectory stays continuous.
  Eigen::Matrix3d R_anchor = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_anchor = Eigen::Vector3d::Zero();
  if (have_window_anchor_) {
    const double yaw_old = yawPitchRoll(window_anchor_.q.toRotationMatrix()).x();
    const double yaw_new = yawPitchRoll(sol.R_w_b[0]).x();
    R_anchor = rotationFromYawPitchRoll(Eigen::Vector3d(yaw_old - yaw_new, 0, 0));
    t_anchor = window_anchor_.p - R_anchor * sol.p_w_b[0];
  }
  for (int k = 0; k <= idx; ++k) {
    setPose(pose_[k], R_anchor * sol.p_w_b[k] + t_anchor, Eigen::Quaterniond(R_anchor * sol.R_w_b[k]));
    Eigen::Map<Eigen::Vector3d>(sb_[k].data()) = R_anchor * sol.v_w_b[k];
    Eigen::Map<Eigen::Vector3d>(sb_[k].data() + 3) = sol.b_a;
    Eigen::Map<Eigen::Vector3d>(sb_[k].data() + 6) = sol.b_g;
  }
  have_anchor_ = have_window_anchor_ = false;
  addEvent(frame.stamp_ns, "init", a.reason);
  return true;
}

void Estimator::repropagateIfBiasMoved(int idx) {
  for (int k = 1; k <= idx; ++k) {
    if (!pre_[k]) continue;
    const Eigen::Map<const Eigen::Vector3d> ba(sb_[k - 1].data() + 3), bg(sb_[k - 1].data() + 6);
    if ((ba - pre_[k]->linearized_ba).norm() <= kRepropagateBa &&
        (bg - pre_[k]->linearized_bg).norm() <= kRepropagateBg)
      continue;
    pre_[k]->repropagate(ba, bg);  // the first-order bias correction no longer holds: re-run eqs. 21-23
    ++repropagations_;
  }
}

// Local BA of eq. 18 over the window.
void Estimator::optimize(int idx) {
  const Stopwatch sw;
  repropagateIfBiasMoved(idx);
  solveLocalBa(idx);
  // Outliers by reprojection error after each solve (part of the module's time, as is the Problem's teardown).
  fm_.removeInvalidDepths();
  fm_.removeOutliers(windowPoses(idx));
  timing_.local_ba_ms = sw.wallMs();
  timing_.local_ba_cpu_ms = sw.cpuMs();
}

void Estimator::solveLocalBa(int idx) {
  const double build_cpu0 = threadCpuMs();
  ceres::Problem::Options popt;
  popt.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  popt.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  // The visual factors come from the pools (no new/delete per update); the few others are owned here.
  popt.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  std::vector<std::unique_ptr<ceres::CostFunction>> owned;
  auto own = [&owned](ceres::CostFunction* f) {
    owned.emplace_back(f);
    return f;
  };
  mono_pool_.restart();
  same_pool_.restart();
  pair_pool_.restart();
  mono_fixed_pool_.restart();
  same_fixed_pool_.restart();
  pair_fixed_pool_.restart();
  const bool fixed_ext = !cfg_.estimate_extrinsic;
  for (int c = 0; c < 2; ++c) fixed_ext_.set(c, ext_[c].data());
  popt.disable_all_safety_checks = true;  // blocks and sizes are ours and fixed; the checks cost per residual
  ceres::Problem problem(popt);
  for (int k = 0; k <= idx; ++k) {
    problem.AddParameterBlock(pose_[k].data(), 7, pose_manifold_.get());
    problem.AddParameterBlock(sb_[k].data(), 9);
  }
  for (int c = 0; c < 2 && !fixed_ext; ++c) problem.AddParameterBlock(ext_[c].data(), 7, pose_manifold_.get());
  // Gauge: with gravity, roll and pitch are observable; position and yaw (4 DOF) are not. Once a prior exists
  // it carries the earlier estimate of the whole window (as in VINS) and the trust region keeps the solution
  // from wandering along the null space, so nothing is fixed. Before the first marginalization (right after
  // initialization) there is no such anchor: the oldest pose is held constant instead, at the initializer's
  // gravity-aligned estimate.
  if (prior_ && prior_->valid) {
    problem.AddResidualBlock(own(new MarginalizationFactor(prior_)), nullptr, prior_blocks_);
  } else {
    problem.SetParameterBlockConstant(pose_[0].data());
  }
  for (int k = 1; k <= idx; ++k) {
    if (!pre_[k] || pre_[k]->sum_dt > 10.0) continue;  // beyond 10 s the linearized covariance is meaningless
    problem.AddResidualBlock(own(new ImuFactor(pre_[k].get(), g_w_)), nullptr, pose_[k - 1].data(),
                             sb_[k - 1].data(), pose_[k].data(), sb_[k].data());
  }
  const double sqrt_info = cfg_.focal() / cfg_.reprojection_sigma_px;
  // The depths are solved in one contiguous buffer in landmark-id order: Ceres orders the blocks of an elimination
  // group by address, so depths scattered over the heap would make the Schur sums (and the trajectory) depend on
  // where malloc put them, which varies with thread timing. Same input, same trajectory.
  ba_landmarks_.clear();
  for (auto& kv : fm_.landmarks()) {
    const Landmark& lm = kv.second;
    if (lm.triangulated && lm.obs.size() >= 2 && lm.start_frame <= idx) ba_landmarks_.push_back(&kv.second);
  }
  ba_depths_.resize(ba_landmarks_.size());
  const int used = static_cast<int>(ba_landmarks_.size());
  for (int u = 0; u < used; ++u) {
    const Landmark& lm = *ba_landmarks_[u];
    double* depth = &ba_depths_[u];
    *depth = lm.inv_depth;
    const int i = lm.start_frame;
    const Eigen::Vector3d& pts_i = lm.obs[0].left;
    problem.AddParameterBlock(depth, 1);
    for (size_t o = 0; o < lm.obs.size(); ++o) {
      const int j = i + static_cast<int>(o);
      const FeatureObservation& ob = lm.obs[o];
      if (o > 0 && ob.has_right) {  // left_i -> left_j stacked on left_i -> right_j (eqs. 24-27), one block
        if (fixed_ext)
          problem.AddResidualBlock(pair_fixed_pool_.get(pts_i, ob.left, ob.right, sqrt_info, &fixed_ext_),
                                   cauchy_.get(), pose_[i].data(), pose_[j].data(), depth);
        else
          problem.AddResidualBlock(pair_pool_.get(pts_i, ob.left, ob.right, sqrt_info), cauchy_.get(),
                                   pose_[i].data(), pose_[j].data(), ext_[0].data(), ext_[1].data(), depth);
      } else if (o > 0) {  // left_i -> left_j only (no right observation in frame j)
        if (fixed_ext)
          problem.AddResidualBlock(mono_fixed_pool_.get(pts_i, ob.left, sqrt_info, &fixed_ext_), cauchy_.get(),
                                   pose_[i].data(), pose_[j].data(), depth);
        else
          problem.AddResidualBlock(mono_pool_.get(pts_i, ob.left, sqrt_info), cauchy_.get(), pose_[i].data(),
                                   pose_[j].data(), ext_[0].data(), depth);
      } else if (ob.has_right) {  // left_i -> right_i (eq. 27 with i = j)
        if (fixed_ext)
          problem.AddResidualBlock(same_fixed_pool_.get(pts_i, ob.right, sqrt_info, &fixed_ext_), cauchy_.get(),
                                   depth);
        else
          problem.AddResidualBlock(same_pool_.get(pts_i, ob.right, sqrt_info), cauchy_.get(), ext_[0].data(),
                                   ext_[1].data(), depth);
      }
    }
  }
  timing_.num_landmarks = used;
  // Landmarks (1-dim inverse depths) are eliminated first: the reduced system holds poses and speed-biases.
  // The small-gain stop only on a non-keyframe update: its frame's observations are dropped after the solve and
  // nothing is linearized at this estimate (the prior is only re-marginalized), so the next update finishes the
  // convergence; a keyframe update fixes its estimate in the prior of the oldest frame and runs to convergence.
  ceres::Solver::Options opt = localBaSolverOptions(cfg_, newest_keyframe_ ? nullptr : &small_gain_stop_);
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (double& d : ba_depths_) ordering->AddElementToGroup(&d, 0);
  for (int k = 0; k <= idx; ++k) {
    ordering->AddElementToGroup(pose_[k].data(), 1);
    ordering->AddElementToGroup(sb_[k].data(), 1);
  }
  for (int c = 0; c < 2 && !fixed_ext; ++c) ordering->AddElementToGroup(ext_[c].data(), 1);
  opt.linear_solver_ordering = ordering;
  timing_.num_residual_blocks = problem.NumResidualBlocks();
  const double solve_cpu0 = threadCpuMs();
  timing_.ba_build_cpu_ms = solve_cpu0 - build_cpu0;
  ceres::Solver::Summary summary;
  ceres::Solve(opt, &problem, &summary);
  timing_.ba_solve_cpu_ms = threadCpuMs() - solve_cpu0;
  timing_.ceres_preprocessor_ms = 1e3 * summary.preprocessor_time_in_seconds;
  timing_.ceres_minimizer_ms = 1e3 * summary.minimizer_time_in_seconds;
  timing_.ceres_postprocessor_ms = 1e3 * summary.postprocessor_time_in_seconds;
  timing_.ceres_linear_solver_ms = 1e3 * summary.linear_solver_time_in_seconds;
  timing_.ceres_residual_ms = 1e3 * summary.residual_evaluation_time_in_seconds;
  timing_.ceres_jacobian_ms = 1e3 * summary.jacobian_evaluation_time_in_seconds;
  // iterations[0] is the evaluation at the start point, not a step.
  timing_.ba_iterations = summary.iterations.empty() ? 0 : static_cast<int>(summary.iterations.size()) - 1;
  timing_.ba_jacobian_evals = summary.num_jacobian_evaluations;
  // Ceres ends a capped solve with NO_CONVERGENCE and "Maximum solver time reached."
  timing_.ba_time_capped = summary.termination_type == ceres::NO_CONVERGENCE &&
                           summary.message.find("Maximum solver time") != std::string::npos;
  for (int u = 0; u < used; ++u) ba_landmarks_[u]->inv_depth = ba_depths_[u];
  // Quaternion blocks stay unit (the manifold keeps them so); guard against drift of the sign convention.
  for (int k = 0; k <= idx; ++k) Eigen::Map<Eigen::Quaterniond>(pose_[k].data() + 3).normalize();
}

// Marginalize the oldest frame (pose, speed-bias and the depths anchored in it) into the prior of eq. 18.
void Estimator::marginalizeOldest(int idx) {
  auto info = std::make_shared<MarginalizationInfo>();
  // Fixed extrinsics stay out of the prior: the local BA never moves them, so their columns would only cost.
  if (!cfg_.estimate_extrinsic)
    for (auto& e : ext_) info->setConstantBlock(e.data());
  ceres::CauchyLoss loss(cfg_.cauchy_scale);
  if (prior_ && prior_->valid) {
    std::vector<int> drop;
    for (size_t b = 0; b < prior_blocks_.size(); ++b)
      if (prior_blocks_[b] == pose_[0].data() || prior_blocks_[b] == sb_[0].data()) drop.push_back(int(b));
    info->addResidualBlock(ResidualBlockInfo(new MarginalizationFactor(prior_), nullptr, prior_blocks_, drop));
  }
  if (pre_[1] && pre_[1]->sum_dt <= 10.0)
    info->addResidualBlock(ResidualBlockInfo(new ImuFactor(pre_[1].get(), g_w_), nullptr,
                                             {pose_[0].data(), sb_[0].data(), pose_[1].data(), sb_[1].data()},
                                             {0, 1}));
  const double sqrt_info = cfg_.focal() / cfg_.reprojection_sigma_px;
  for (auto& kv : fm_.landmarks()) {
    Landmark& lm = kv.second;
    if (lm.start_frame != 0 || !lm.triangulated || lm.obs.size() < 2) continue;
    const Eigen::Vector3d& pts_i = lm.obs[0].left;
    for (size_t o = 0; o < lm.obs.size() && static_cast<int>(o) <= idx; ++o) {
      const int j = static_cast<int>(o);
      const FeatureObservation& ob = lm.obs[o];
      // The same blocks as in the local BA (the pair in one block, one Cauchy loss on it).
      if (o > 0 && ob.has_right)
        info->addResidualBlock(
            ResidualBlockInfo(new StereoPairFactor(pts_i, ob.left, ob.right, sqrt_info), &loss,
                              {pose_[0].data(), pose_[j].data(), ext_[0].data(), ext_[1].data(), &lm.inv_depth},
                              {0, 4}));
      else if (o > 0)
        info->addResidualBlock(ResidualBlockInfo(new MonoReprojectionFactor(pts_i, ob.left, sqrt_info), &loss,
                                                 {pose_[0].data(), pose_[j].data(), ext_[0].data(), &lm.inv_depth},
                                                 {0, 3}));
      else if (ob.has_right)
        info->addResidualBlock(ResidualBlockInfo(new StereoSameFrameFactor(pts_i, ob.right, sqrt_info), &loss,
                                                 {ext_[0].data(), ext_[1].data(), &lm.inv_depth}, {2}));
    }
  }
  std::unordered_map<long, double*> shift;
  for (int k = 1; k <= idx; ++k) {
    shift[reinterpret_cast<long>(pose_[k].data())] = pose_[k - 1].data();
    shift[reinterpret_cast<long>(sb_[k].data())] = sb_[k - 1].data();
  }
  for (int c = 0; c < 2; ++c) shift[reinterpret_cast<long>(ext_[c].data())] = ext_[c].data();
  adoptPrior(info, shift);
}

void Estimator::adoptPrior(const std::shared_ptr<MarginalizationInfo>& info, std::unordered_map<long, double*>& shift) {
  // An unusable Schur complement drops the prior rather than keep a wrong one.
  if (!finishMarginalization(info.get())) {
    prior_.reset();
    prior_blocks_.clear();
    return;
  }
  prior_blocks_ = info->getParameterBlocks(shift);
  prior_ = info;
  prior_->factors.clear();  // only marginalize() reads them; keeps old priors from chaining in memory
}

// Dropping the second newest frame: its measurements are discarded (IMU merged), but if the prior holds its
// states they are marginalized out of the prior so it stays consistent.
void Estimator::marginalizeSecondNewest(int idx) {
  const int drop_k = idx - 1;
  if (!prior_ || !prior_->valid) return;
  std::vector<int> drop;
  for (size_t b = 0; b < prior_blocks_.size(); ++b) {
    if (prior_blocks_[b] == sb_[drop_k].data()) {
      // The speed-bias block cannot stay: the merged IMU factor now links drop_k - 1 to the newest frame.
      drop.push_back(int(b));
    }
    if (prior_blocks_[b] == pose_[drop_k].data()) drop.push_back(int(b));
  }
  std::unordered_map<long, double*> shift;
  for (int k = 0; k <= idx; ++k) {
    double* to_pose = k == idx ? pose_[drop_k].data() : pose_[k].data();
    double* to_sb = k == idx ? sb_[drop_k].data() : sb_[k].data();
    if (k == drop_k) continue;
    shift[reinterpret_cast<long>(pose_[k].data())] = to_pose;
    shift[reinterpret_cast<long>(sb_[k].data())] = to_sb;
  }
  for (int c = 0; c < 2; ++c) shift[reinterpret_cast<long>(ext_[c].data())] = ext_[c].data();
  if (drop.empty()) {
    // Nothing of the dropped frame in the prior: only the newest frame's blocks move.
    for (auto& b : prior_blocks_) b = shift.at(reinterpret_cast<long>(b));
    // MarginalizationInfo keeps the pre-shift addresses only for bookkeeping; the factor uses prior_blocks_.
    return;
  }
  auto info = std::make_shared<MarginalizationInfo>();
  info->addResidualBlock(ResidualBlockInfo(new MarginalizationFactor(prior_), nullptr, prior_blocks_, drop));
  adoptPrior(info, shift);
}

void Estimator::slideWindow(bool keyframe, bool tracking) {
  const int idx = n_ - 1;  // == window_size
  if (keyframe) {
    if (tracking) marginalizeOldest(idx);
    const WindowPoses before = windowPoses(idx);
    for (int k = 0; k < idx; ++k) {
      pose_[k] = pose_[k + 1];
      sb_[k] = sb_[k + 1];
      stamp_[k] = stamp_[k + 1];
      pre_[k] = std::move(pre_[k + 1]);
    }
    pre_[0].reset();
    fm_.removeOldest(tracking ? &before : nullptr);
  } else {
    if (tracking) marginalizeSecondNewest(idx);
    // Merge the IMU of the dropped frame into the interval that now reaches the newest frame.
    pre_[idx - 1]->append(*pre_[idx]);
    pose_[idx - 1] = pose_[idx];
    sb_[idx - 1] = sb_[idx];
    stamp_[idx - 1] = stamp_[idx];
    fm_.removeFrame(idx - 1);
  }
  pre_[idx].reset();
  n_ = idx;
}

}  // namespace vins_estimator
