#include "feature_tracker/tracker.h"

#include <algorithm>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "vins_core/stamp_jump.h"
#include "vins_core/stopwatch.h"

namespace feature_tracker {

namespace {
using vins_core::Stopwatch;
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

void StereoTracker::resetOnClockJump(int64_t stamp_ns) {
  if (vins_core::classifyStampJump(prev_stamp_, stamp_ns, cfg_.max_stamp_jump) == vins_core::StampJump::kNone) return;
  last_clock_jump_ = vins_core::describeStampJump(prev_stamp_, stamp_ns, cfg_.max_stamp_jump);
  ++clock_jumps_;
  // Tracks, detection clock and gyro buffer restart as at the first frame; ids keep counting (never reused).
  tracks_.clear();
  prev_stamp_ = last_detection_ns_ = -1;
  predictor_.clear();
}

vins_core::FeatureFrame StereoTracker::track(int64_t stamp_ns, const cv::Mat& left_in, const cv::Mat& right_in) {
  checkImage(left_in, "left image (cam0)", cfg_.calib.cam0);
  checkImage(right_in, "right image (cam1)", cfg_.calib.cam1);
  resetOnClockJump(stamp_ns);
  if (prev_stamp_ >= 0 && stamp_ns <= prev_stamp_) {
    std::ostringstream os;
    os << "stereo pair stamp " << stamp_ns << " ns is not after the previous one (" << prev_stamp_ << " ns)";
    throw ImageError(os.str());
  }
  const Stopwatch t_start;
  timing_ = vins_core::FrontendTiming();
  stats_ = TrackingStats();
  cv::Mat left, right;  // never written in place: they may share the caller's buffers
  prepareImages(left_in, right_in, &left, &right);

  std::vector<cv::Point2f> prev_uv(tracks_.size());
  for (size_t i = 0; i < tracks_.size(); ++i) prev_uv[i] = tracks_[i].uv;
  stats_.prev_features = static_cast<int>(tracks_.size());
  const std::vector<cv::Point2f> guess = predict(stamp_ns, prev_uv);
  FrameTracks f = trackTemporal(prev_uv, guess);
  rejectTemporalOutliers(&f);
  stats_.tracked = static_cast<int>(f.next.size());
  recordPredictions(prev_uv, guess, f.next);
  f.num_tracked = f.next.size();
  detect(stamp_ns, left, &f.next);
  matchStereo(left, right, &f.next);
  rejectStereoOutliers(&f);

  vins_core::FeatureFrame frame = output(stamp_ns, f);
  finishFrame(stamp_ns, left_in, right_in);
  timing_.num_features = static_cast<int>(frame.features.size());
  timing_.num_stereo = stats_.stereo_matched;
  t_start.addTo(&timing_.total_ms, &timing_.total_cpu_ms);
  return frame;
}

// Optional CLAHE, then the left pyramid (with derivatives: the source of three KLT calls), timed as tracking.
void StereoTracker::prepareImages(const cv::Mat& left_in, const cv::Mat& right_in, cv::Mat* left, cv::Mat* right) {
  const Stopwatch t;
  if (cfg_.equalize) {
    cv::Ptr<cv::CLAHE> clahe = cv::createCLAHE(3.0, cv::Size(8, 8));
    clahe->apply(left_in, *left);
    clahe->apply(right_in, *right);
  } else {
    *left = left_in;
    *right = right_in;
  }
  buildPyramid(*left, klt_, true, &left_pyr_);
  t.addTo(&timing_.tracking_ms, &timing_.tracking_cpu_ms);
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
