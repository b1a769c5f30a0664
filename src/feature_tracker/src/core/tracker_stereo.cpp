// Stereo matching of StereoTracker (paper 2.1): the right image brought to the left one's brightness, left -> right
// KLT with the eq. 6-7 prediction and the eq. 8-14 epipolar check (StereoMatcher), then F-RANSAC on the stereo
// pair and between the last two right frames.
#include <cmath>

#include "feature_tracker/outlier_rejector.h"
#include "feature_tracker/tracker.h"
#include "tracker_util.h"
#include "vins_core/stopwatch.h"

namespace feature_tracker {

using vins_core::Stopwatch;

// KLT assumes equal brightness; EuRoC's right camera is ~20 % darker, which breaks matches on weak texture.
cv::Mat StereoTracker::gainCompensated(const cv::Mat& left, const cv::Mat& right) {
  if (!cfg_.stereo_gain_compensation) return right;
  const int ml = medianIntensity(left), mr = medianIntensity(right);
  const double gain = mr > 0 ? static_cast<double>(ml) / mr : 1.0;
  if (gain > 0.5 && gain < 2.0 && std::abs(gain - 1.0) > 0.02) {
    right.convertTo(right_gain_, CV_8U, gain);  // own buffer: `right` may be the caller's image
    stats_.stereo_gain = gain;
    return right_gain_;
  }
  return right;
}

void StereoTracker::matchStereo(const cv::Mat& left, const cv::Mat& right, std::vector<Track>* next) {
  const Stopwatch t;
  const cv::Mat right_matched = gainCompensated(left, right);
  // Derivatives only when the reverse check tracks from the right image back into the left.
  buildPyramid(right_matched, stereo_klt_, stereo_klt_.flow_back, &right_pyr_);
  std::vector<cv::Point2f> luv(next->size());
  std::vector<Eigen::Vector3d> lnorm(next->size());
  for (size_t i = 0; i < next->size(); ++i) {
    luv[i] = (*next)[i].uv;
    lnorm[i] = (*next)[i].norm;
  }
  const std::vector<StereoMatch> m = stereo_.match(left_pyr_, right_pyr_, luv, lnorm, stereo_klt_);
  stats_.stereo_attempted = static_cast<int>(m.size());
  for (size_t i = 0; i < m.size(); ++i) {
    if (m[i].klt != KltResult::kOk) ++stats_.stereo_klt_failed;
    if (m[i].epipolar_rejected) ++stats_.stereo_epipolar_rejected;
    if (!m[i].ok) continue;
    Track& tr = (*next)[i];
    tr.has_right = true;
    tr.right_uv = m[i].right_uv;
    tr.right_norm = m[i].right_norm;
  }
  stats_.mean_disparity_px = stereo_.meanDisparity();
  t.addTo(&timing_.stereo_ms, &timing_.stereo_cpu_ms);
}

// F-RANSAC on the stereo pair, then between the last two right frames (temporal tracks only); the stereo
// bookkeeping is part of the same module's time.
namespace {
// The stereo matches of next[idx[k]] that F-RANSAC on (a, b) rejects lose their right observation; counted.
template <class Track>
void dropRejectedRightMatches(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b,
                              const std::vector<size_t>& idx, double threshold, std::vector<Track>* next,
                              int* rejected) {
  const std::vector<bool> keep = fundamentalInliers(a, b, threshold);
  for (size_t k = 0; k < idx.size(); ++k)
    if (!keep[k]) {
      (*next)[idx[k]].has_right = false;
      ++*rejected;
    }
}
}  // namespace

void StereoTracker::rejectStereoOutliers(FrameTracks* f) {
  const Stopwatch t;
  std::vector<Track>& next = f->next;
  std::vector<size_t> idx;
  std::vector<cv::Point2f> a, b;
  for (size_t i = 0; i < next.size(); ++i) {
    if (!next[i].has_right) continue;
    idx.push_back(i);
    a.push_back(toCv(cam_l_->undistortedPixel(next[i].norm)));
    b.push_back(toCv(cam_r_->undistortedPixel(next[i].right_norm)));
  }
  dropRejectedRightMatches(a, b, idx, cfg_.F_threshold, &next, &stats_.ransac_stereo_rejected);
  idx.clear();
  a.clear();
  b.clear();
  for (size_t i = 0; i < f->num_tracked; ++i) {
    if (!next[i].has_right || !f->prev_of[i].has_right) continue;
    idx.push_back(i);
    a.push_back(toCv(cam_r_->undistortedPixel(f->prev_of[i].right_norm)));
    b.push_back(toCv(cam_r_->undistortedPixel(next[i].right_norm)));
  }
  dropRejectedRightMatches(a, b, idx, cfg_.F_threshold, &next, &stats_.ransac_right_rejected);
  updateStereoBookkeeping(&next);
  t.addTo(&timing_.ransac_ms, &timing_.ransac_cpu_ms);
}

}  // namespace feature_tracker
