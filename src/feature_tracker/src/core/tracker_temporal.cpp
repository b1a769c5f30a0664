// Temporal tracking of StereoTracker (paper 2.1): the eq. 1-5 prediction of the previous left features, KLT from
// that guess with the reverse check, and F-RANSAC between the last two left frames.
#include <cmath>

#include "feature_tracker/outlier_rejector.h"
#include "feature_tracker/tracker.h"
#include "tracker_util.h"
#include "vins_core/stopwatch.h"

namespace feature_tracker {

using vins_core::Stopwatch;

// eqs. 1-5: the previous left features predicted in this frame (unchanged without IMU over the interval).
std::vector<cv::Point2f> StereoTracker::predict(int64_t stamp_ns, const std::vector<cv::Point2f>& prev_uv) {
  const Stopwatch t;
  std::vector<cv::Point2f> guess = prev_uv;
  if (!tracks_.empty() && cfg_.use_imu_prediction) {
    Eigen::Matrix3d R_bk_bk1;
    if (predictor_.integrate(prev_stamp_ + td_ns_, stamp_ns + td_ns_, &R_bk_bk1)) {  // on the IMU clock
      stats_.R_ck1_ck = predictor_.cameraRotation(R_bk_bk1);                  // eq. 4
      guess = RotationPredictor::predict(*cam_l_, stats_.R_ck1_ck, prev_uv);  // eq. 5
      stats_.prediction_used = true;
    }
  }
  t.addTo(&timing_.prediction_ms, &timing_.prediction_cpu_ms);
  return guess;
}

// KLT of the previous left features from their guesses, reverse check; the survivors lifted to the normalized plane.
StereoTracker::FrameTracks StereoTracker::trackTemporal(const std::vector<cv::Point2f>& prev_uv,
                                                        const std::vector<cv::Point2f>& guess) {
  const Stopwatch t;
  std::vector<cv::Point2f> cur_uv;
  // A rotation-compensated guess leaves only the translation-induced motion: fewer coarse levels are needed.
  const std::vector<KltResult> st =
      trackKlt(prev_left_pyr_, left_pyr_, prev_uv, guess, &cur_uv, stats_.prediction_used ? klt_predicted_ : klt_);
  FrameTracks f;
  std::vector<double> guess_err;
  f.next.reserve(cfg_.max_cnt);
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
    Track tr = tracks_[i];
    tr.uv = cur_uv[i];
    tr.norm = n;
    tr.count += 1;
    tr.has_right = false;
    f.next.push_back(tr);
    f.prev_of.push_back(tracks_[i]);
  }
  if (!guess_err.empty()) {
    double s = 0;
    for (double v : guess_err) s += v;
    stats_.mean_guess_error_px = s / guess_err.size();
    stats_.median_guess_error_px = upperMedian(guess_err);
  }
  t.addTo(&timing_.tracking_ms, &timing_.tracking_cpu_ms);
  return f;
}

// F-RANSAC between the last two left frames on undistorted pixels.
void StereoTracker::rejectTemporalOutliers(FrameTracks* f) {
  const Stopwatch t;
  std::vector<Track>& next = f->next;
  std::vector<Track>& prev_of = f->prev_of;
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
  t.addTo(&timing_.ransac_ms, &timing_.ransac_cpu_ms);
}

// For drawDebug(): the previous position and the prediction of each surviving track.
void StereoTracker::recordPredictions(const std::vector<cv::Point2f>& prev_uv, const std::vector<cv::Point2f>& guess,
                                      const std::vector<Track>& next) {
  debug_prev_.clear();
  debug_pred_.clear();
  debug_pred_ids_.clear();
  for (size_t i = 0, k = 0; i < tracks_.size() && k < next.size(); ++i) {
    if (tracks_[i].id == next[k].id) {
      debug_prev_.push_back(prev_uv[i]);
      debug_pred_.push_back(guess[i]);
      debug_pred_ids_.push_back(next[k].id);
      ++k;
    }
  }
}

}  // namespace feature_tracker
