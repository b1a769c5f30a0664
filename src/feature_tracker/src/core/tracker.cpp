#include "feature_tracker/tracker.h"

#include <algorithm>
#include <cmath>
#include <sstream>


#include <opencv2/imgproc.hpp>

#include "feature_tracker/detector.h"
#include "feature_tracker/outlier_rejector.h"
#include "vins_core/stopwatch.h"

namespace feature_tracker {

namespace {
using vins_core::Stopwatch;
cv::Point2f toCv(const Eigen::Vector2d& v) { return cv::Point2f(static_cast<float>(v.x()), static_cast<float>(v.y())); }
// Median intensity from the histogram of every second pixel of every second row (robust to a bright occluder in
// one view, unlike the mean).
int medianIntensity(const cv::Mat& img) {
  int hist[256] = {0};
  size_t n = 0;
  for (int r = 0; r < img.rows; r += 2) {
    const uchar* p = img.ptr<uchar>(r);
    for (int c = 0; c < img.cols; c += 2, ++n) ++hist[p[c]];
  }
  const size_t half = n / 2;
  size_t acc = 0;
  for (int i = 0; i < 256; ++i)
    if ((acc += hist[i]) >= half) return i;
  return 255;
}
double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}
}  // namespace

StereoTracker::StereoTracker(const TrackerConfig& cfg)
    : cfg_(cfg),
      cam_l_(vins_core::makeCameraModel(cfg.calib.cam0)),
      cam_r_(vins_core::makeCameraModel(cfg.calib.cam1)),
      predictor_(cfg.calib.cam0.R_b_c()),
      stereo_(cam_l_, cam_r_, cfg.calib.T_c1_c0(), cfg.stereo_offset_gain, cfg.epipolar_max_px),
      coverage_(cv::Size(cfg.calib.cam0.width, cfg.calib.cam0.height)) {
  klt_.window = cfg.klt_window;
  klt_.levels = cfg.klt_pyramid_levels;
  klt_.flow_back = cfg.flow_back;
  klt_predicted_ = klt_;
  klt_predicted_.levels = cfg.klt_pyramid_levels_predicted;
  stereo_klt_ = klt_;
  stereo_klt_.flow_back = cfg.stereo_flow_back;
  stereo_klt_.levels = cfg.stereo_pyramid_levels;
}

void StereoTracker::addImu(int64_t t_ns, const Eigen::Vector3d& gyro) { predictor_.addGyro(t_ns, gyro); }

void StereoTracker::setGyroBias(const Eigen::Vector3d& b_g) {
  if (b_g.allFinite()) predictor_.setGyroBias(b_g);
}

void StereoTracker::checkImage(const cv::Mat& img, const std::string& stream, const vins_core::CameraCalib& calib) const {
  std::ostringstream os;
  if (img.empty()) {
    os << stream << ": empty image";
  } else if (img.type() != CV_8UC1) {
    os << stream << ": expected an 8-bit single-channel (mono8) image, got " << img.channels() << " channel(s) of depth "
       << (img.depth() == CV_8U ? "8U" : img.depth() == CV_16U ? "16U" : img.depth() == CV_32F ? "32F" : "other");
  } else if (img.cols != calib.width || img.rows != calib.height) {
    os << stream << ": image is " << img.cols << "x" << img.rows << " but the configuration (" << cfg_.source_file
       << ") says " << calib.width << "x" << calib.height;
  } else {
    return;
  }
  throw ImageError(os.str());
}

bool StereoTracker::detectionDue(int64_t stamp_ns) const {
  if (last_detection_ns_ < 0 || tracks_.empty()) return true;
  const double period_ns = 1e9 / cfg_.detection_rate;
  // Half a frame of slack so that a 20 Hz camera detects on every second frame despite stamp jitter.
  const double half_frame = prev_stamp_ >= 0 ? 0.5 * static_cast<double>(stamp_ns - prev_stamp_) : 0.0;
  return static_cast<double>(stamp_ns - last_detection_ns_) + half_frame >= period_ns;
}

vins_core::FeatureFrame StereoTracker::track(int64_t stamp_ns, const cv::Mat& left_in, const cv::Mat& right_in) {
  checkImage(left_in, "left image (cam0)", cfg_.calib.cam0);
  checkImage(right_in, "right image (cam1)", cfg_.calib.cam1);
  if (prev_stamp_ >= 0 && stamp_ns <= prev_stamp_) {
    std::ostringstream os;
    os << "stereo pair stamp " << stamp_ns << " ns is not after the previous one (" << prev_stamp_ << " ns)";
    throw ImageError(os.str());
  }
  const Stopwatch t_start;
  timing_ = vins_core::FrontendTiming();
  stats_ = TrackingStats();

  cv::Mat left, right;  // never written in place: they may share the caller's buffers
  Stopwatch t0;
  if (cfg_.equalize) {
    cv::Ptr<cv::CLAHE> clahe = cv::createCLAHE(3.0, cv::Size(8, 8));
    clahe->apply(left_in, left);
    clahe->apply(right_in, right);
  } else {
    left = left_in;
    right = right_in;
  }
  buildPyramid(left, klt_, true, &left_pyr_);  // with derivatives: the source of three KLT calls
  const Pyramid& left_pyr = left_pyr_;
  t0.addTo(&timing_.tracking_ms, &timing_.tracking_cpu_ms);

  // ---- eqs. 1-5: predict the previous left features in this frame ----
  t0.restart();
  std::vector<cv::Point2f> prev_uv(tracks_.size());
  for (size_t i = 0; i < tracks_.size(); ++i) prev_uv[i] = tracks_[i].uv;
  std::vector<cv::Point2f> guess = prev_uv;
  stats_.prev_features = static_cast<int>(tracks_.size());
  if (!tracks_.empty() && cfg_.use_imu_prediction) {
    Eigen::Matrix3d R_bk_bk1;
    if (predictor_.integrate(prev_stamp_, stamp_ns, &R_bk_bk1)) {
      stats_.R_ck1_ck = predictor_.cameraRotation(R_bk_bk1);  // eq. 4
      guess = RotationPredictor::predict(*cam_l_, stats_.R_ck1_ck, prev_uv);  // eq. 5
      stats_.prediction_used = true;
    }
  }
  t0.addTo(&timing_.prediction_ms, &timing_.prediction_cpu_ms);

  // ---- temporal KLT with the prediction as initial guess, reverse check ----
  t0.restart();
  std::vector<cv::Point2f> cur_uv;
  // A rotation-compensated guess leaves only the translation-induced motion: fewer coarse levels are needed.
  const std::vector<KltResult> st =
      trackKlt(prev_left_pyr_, left_pyr, prev_uv, guess, &cur_uv, stats_.prediction_used ? klt_predicted_ : klt_);
  std::vector<Track> next;
  std::vector<Track> prev_of;  // the previous state of each surviving track (for RANSAC and velocity)
  std::vector<double> guess_err;
  next.reserve(cfg_.max_cnt);
  stats_.klt_attempted = static_cast<int>(prev_uv.size());
  for (size_t i = 0; i < st.size(); ++i) {
    if (st[i] == KltResult::kLost || st[i] == KltResult::kOutside) {
      ++stats_.klt_lost;
      continue;
    }
    const cv::Point2f e = cur_uv[i] - guess[i];
    guess_err.push_back(std::hypot(e.x, e.y));
    if (st[i] == KltResult::kFlowBack) {
      ++stats_.flow_back_rejected;
      continue;
    }
    Eigen::Vector3d n;
    if (!cam_l_->liftNormalized(Eigen::Vector2d(cur_uv[i].x, cur_uv[i].y), &n)) {
      ++stats_.klt_lost;
      continue;
    }
    Track t = tracks_[i];
    t.uv = cur_uv[i];
    t.norm = n;
    t.count += 1;
    t.has_right = false;
    next.push_back(t);
    prev_of.push_back(tracks_[i]);
  }
  if (!guess_err.empty()) {
    double s = 0;
    for (double v : guess_err) s += v;
    stats_.mean_guess_error_px = s / guess_err.size();
    stats_.median_guess_error_px = median(guess_err);
  }
  t0.addTo(&timing_.tracking_ms, &timing_.tracking_cpu_ms);

  // ---- F-RANSAC between the last two left frames ----
  t0.restart();
  {
    std::vector<cv::Point2f> a(next.size()), b(next.size());
    for (size_t i = 0; i < next.size(); ++i) {
      a[i] = toCv(cam_l_->undistortedPixel(prev_of[i].norm));
      b[i] = toCv(cam_l_->undistortedPixel(next[i].norm));
    }
    const std::vector<bool> keep = fundamentalInliers(a, b, cfg_.F_threshold);
    size_t j = 0;
    for (size_t i = 0; i < next.size(); ++i) {
      if (!keep[i]) {
        ++stats_.ransac_left_rejected;
        continue;
      }
      next[j] = next[i];
      prev_of[j] = prev_of[i];
      ++j;
    }
    next.resize(j);
    prev_of.resize(j);
  }
  t0.addTo(&timing_.ransac_ms, &timing_.ransac_cpu_ms);
  stats_.tracked = static_cast<int>(next.size());

  // Debug: predictions of the surviving tracks.
  debug_prev_.clear();
  debug_pred_.clear();
  debug_pred_ids_.clear();
  for (size_t i = 0, k = 0; i < st.size() && k < next.size(); ++i) {
    if (tracks_[i].id == next[k].id) {
      debug_prev_.push_back(prev_uv[i]);
      debug_pred_.push_back(guess[i]);
      debug_pred_ids_.push_back(next[k].id);
      ++k;
    }
  }

  // ---- Shi-Tomasi detection at detection_rate ----
  const size_t num_tracked = next.size();
  const bool detect_now = detectionDue(stamp_ns);
  if (detect_now && static_cast<int>(next.size()) < cfg_.max_cnt) {  // else no corner is wanted: skip the masks
    t0.restart();
    std::vector<cv::Point2f> existing(next.size());
    for (size_t i = 0; i < next.size(); ++i) existing[i] = next[i].uv;
    DetectorOptions d;
    d.max_cnt = cfg_.max_cnt;
    d.min_dist = cfg_.min_dist;
    d.quality_level = cfg_.quality_level;
    d.level = 2 * cfg_.detection_level < static_cast<int>(left_pyr.size()) ? cfg_.detection_level : 0;
    // The pyramid stores [image, derivatives] per level; level 0 is `left` itself.
    const cv::Mat& det_img = d.level == 0 ? left : left_pyr[2 * d.level];
    const cv::Mat allowed = cfg_.stereo_aware_detection ? coverage_.detectionMask() : cv::Mat();
    for (const cv::Point2f& p : detectNewFeatures(det_img, existing, d, allowed, left)) {
      Track t;
      if (!cam_l_->liftNormalized(Eigen::Vector2d(p.x, p.y), &t.norm)) continue;
      t.id = next_id_++;
      t.count = 1;
      t.uv = p;
      next.push_back(t);
      ++stats_.detected;
    }
    t0.addTo(&timing_.detection_ms, &timing_.detection_cpu_ms);
  }

  if (detect_now) {
    last_detection_ns_ = stamp_ns;
    timing_.detected = true;
  }

  // ---- stereo matching, eqs. 6-14 ----
  t0.restart();
  // KLT assumes equal brightness; EuRoC's right camera is ~20 % darker, which breaks matches on weak texture.
  cv::Mat right_matched = right;
  if (cfg_.stereo_gain_compensation) {
    const int ml = medianIntensity(left), mr = medianIntensity(right);
    const double gain = mr > 0 ? static_cast<double>(ml) / mr : 1.0;
    if (gain > 0.5 && gain < 2.0 && std::abs(gain - 1.0) > 0.02) {
      right.convertTo(right_gain_, CV_8U, gain);  // own buffer: `right` may be the caller's image
      right_matched = right_gain_;
      stats_.stereo_gain = gain;
    }
  }
  // Derivatives only when the reverse check tracks from the right image back into the left.
  buildPyramid(right_matched, stereo_klt_, stereo_klt_.flow_back, &right_pyr_);
  const Pyramid& right_pyr = right_pyr_;
  {
    std::vector<cv::Point2f> luv(next.size());
    std::vector<Eigen::Vector3d> lnorm(next.size());
    for (size_t i = 0; i < next.size(); ++i) {
      luv[i] = next[i].uv;
      lnorm[i] = next[i].norm;
    }
    const std::vector<StereoMatch> m = stereo_.match(left_pyr, right_pyr, luv, lnorm, stereo_klt_);
    stats_.stereo_attempted = static_cast<int>(m.size());
    for (size_t i = 0; i < m.size(); ++i) {
      if (m[i].klt != KltResult::kOk) ++stats_.stereo_klt_failed;
      if (m[i].epipolar_rejected) ++stats_.stereo_epipolar_rejected;
      if (!m[i].ok) continue;
      next[i].has_right = true;
      next[i].right_uv = m[i].right_uv;
      next[i].right_norm = m[i].right_norm;
    }
    stats_.mean_disparity_px = stereo_.meanDisparity();
  }
  t0.addTo(&timing_.stereo_ms, &timing_.stereo_cpu_ms);

  // ---- F-RANSAC on the stereo pair and between the last two right frames ----
  t0.restart();
  {
    std::vector<size_t> idx;
    std::vector<cv::Point2f> a, b;
    for (size_t i = 0; i < next.size(); ++i) {
      if (!next[i].has_right) continue;
      idx.push_back(i);
      a.push_back(toCv(cam_l_->undistortedPixel(next[i].norm)));
      b.push_back(toCv(cam_r_->undistortedPixel(next[i].right_norm)));
    }
    const std::vector<bool> keep = fundamentalInliers(a, b, cfg_.F_threshold);
    for (size_t k = 0; k < idx.size(); ++k)
      if (!keep[k]) {
        next[idx[k]].has_right = false;
        ++stats_.ransac_stereo_rejected;
      }
    idx.clear();
    a.clear();
    b.clear();
    for (size_t i = 0; i < num_tracked; ++i) {
      if (!next[i].has_right || !prev_of[i].has_right) continue;
      idx.push_back(i);
      a.push_back(toCv(cam_r_->undistortedPixel(prev_of[i].right_norm)));
      b.push_back(toCv(cam_r_->undistortedPixel(next[i].right_norm)));
    }
    const std::vector<bool> keep_r = fundamentalInliers(a, b, cfg_.F_threshold);
    for (size_t k = 0; k < idx.size(); ++k)
      if (!keep_r[k]) {
        next[idx[k]].has_right = false;
        ++stats_.ransac_right_rejected;
      }
  }
  // Stereo bookkeeping: learn where the right camera sees the left image, retire tracks that stay mono.
  for (Track& t : next) {
    coverage_.update(t.uv, t.has_right);
    t.mono_frames = t.has_right ? 0 : t.mono_frames + 1;
  }
  t0.addTo(&timing_.ransac_ms, &timing_.ransac_cpu_ms);

  // ---- output ----
  vins_core::FeatureFrame frame;
  frame.stamp_ns = stamp_ns;
  frame.features.reserve(next.size());
  const double dt = prev_stamp_ >= 0 ? 1e-9 * static_cast<double>(stamp_ns - prev_stamp_) : 0.0;
  std::vector<Track> kept;
  kept.reserve(next.size());
  for (size_t i = 0; i < next.size(); ++i) {
    const Track& t = next[i];
    if (cfg_.max_mono_frames > 0 && t.mono_frames >= cfg_.max_mono_frames) {
      ++stats_.dropped_mono;
      continue;
    }
    kept.push_back(t);
    vins_core::FeaturePoint f;
    f.id = t.id;
    f.left_norm = t.norm;
    f.left_uv = Eigen::Vector2d(t.uv.x, t.uv.y);
    if (i < num_tracked && dt > 0) f.left_velocity = (t.norm - prev_of[i].norm).head<2>() / dt;
    f.has_right = t.has_right;
    if (t.has_right) {
      f.right_norm = t.right_norm;
      f.right_uv = Eigen::Vector2d(t.right_uv.x, t.right_uv.y);
      ++stats_.stereo_matched;
      stats_.epipolar_px.push_back(stereo_.epipolar().distancePx(t.norm, t.right_norm));
    }
    f.track_count = t.count;
    frame.features.push_back(f);
  }

  tracks_ = std::move(kept);
  std::swap(prev_left_pyr_, left_pyr_);  // next frame builds into the older buffers
  prev_stamp_ = stamp_ns;
  predictor_.discardBefore(stamp_ns);
  // For drawDebug(): level 0 of each pyramid is already a copy (buildOpticalFlowPyramid pads it), so the caller may
  // reuse its buffers; copy only if the pyramid adopted the caller's buffer. The right one is gain-compensated.
  // The views stay valid until the next track() rebuilds these pyramids in place.
  auto own = [](const cv::Mat& level0, const cv::Mat& caller) {
    return level0.datastart == caller.datastart ? level0.clone() : level0;
  };
  left_img_ = own(prev_left_pyr_[0], left_in);
  right_img_ = own(right_pyr[0], right_in);
  timing_.num_features = static_cast<int>(frame.features.size());
  timing_.num_stereo = stats_.stereo_matched;
  t_start.addTo(&timing_.total_ms, &timing_.total_cpu_ms);
  return frame;
}

cv::Mat StereoTracker::drawDebug() const {
  if (left_img_.empty()) return cv::Mat();
  cv::Mat l, r, out;
  cv::cvtColor(left_img_, l, cv::COLOR_GRAY2BGR);
  cv::cvtColor(right_img_, r, cv::COLOR_GRAY2BGR);
  cv::hconcat(l, r, out);
  const cv::Point2f shift(static_cast<float>(left_img_.cols), 0.f);
  // Tracks: red when new, blue when seen 20 frames or more.
  for (const Track& t : tracks_) {
    const double a = std::min(1.0, t.count / 20.0);
    const cv::Scalar color(255 * a, 0, 255 * (1 - a));
    cv::circle(out, t.uv, 2, color, 2);
    if (t.has_right) {
      cv::circle(out, t.right_uv + shift, 2, cv::Scalar(0, 255, 0), 2);
      cv::line(out, t.uv, t.right_uv + shift, cv::Scalar(0, 160, 0), 1);
    }
  }
  // Previous position -> IMU prediction (eq. 5), yellow.
  for (size_t i = 0; i < debug_pred_.size(); ++i) {
    cv::line(out, debug_prev_[i], debug_pred_[i], cv::Scalar(0, 255, 255), 1);
    cv::drawMarker(out, debug_pred_[i], cv::Scalar(0, 255, 255), cv::MARKER_CROSS, 5, 1);
  }
  return out;
}

}  // namespace feature_tracker
