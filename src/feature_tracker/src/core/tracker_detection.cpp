// Feature detection of StereoTracker (paper 2.1): Shi-Tomasi corners at detection_rate, away from the tracked
// features and (stereo-aware) where the right camera sees the left image.
#include "feature_tracker/detector.h"
#include "feature_tracker/tracker.h"
#include "vins_core/stopwatch.h"

namespace feature_tracker {

bool StereoTracker::detectionDue(int64_t stamp_ns) const {
  if (last_detection_ns_ < 0 || tracks_.empty()) return true;
  const double period_ns = 1e9 / cfg_.detection_rate;
  // Half a frame of slack so that a 20 Hz camera detects on every second frame despite stamp jitter.
  const double half_frame = prev_stamp_ >= 0 ? 0.5 * static_cast<double>(stamp_ns - prev_stamp_) : 0.0;
  return static_cast<double>(stamp_ns - last_detection_ns_) + half_frame >= period_ns;
}

void StereoTracker::detect(int64_t stamp_ns, const cv::Mat& left, std::vector<Track>* next) {
  const bool detect_now = detectionDue(stamp_ns);
  if (detect_now && static_cast<int>(next->size()) < cfg_.max_cnt) {  // else no corner is wanted: skip the masks
    const vins_core::Stopwatch t;
    std::vector<cv::Point2f> existing(next->size());
    for (size_t i = 0; i < next->size(); ++i) existing[i] = (*next)[i].uv;
    DetectorOptions d;
    d.max_cnt = cfg_.max_cnt;
    d.min_dist = cfg_.min_dist;
    d.quality_level = cfg_.quality_level;
    d.level = 2 * cfg_.detection_level < static_cast<int>(left_pyr_.size()) ? cfg_.detection_level : 0;
    // The pyramid stores [image, derivatives] per level; level 0 is `left` itself.
    const cv::Mat& det_img = d.level == 0 ? left : left_pyr_[2 * d.level];
    const cv::Mat allowed = cfg_.stereo_aware_detection ? coverage_.detectionMask() : cv::Mat();
    for (const cv::Point2f& p : detectNewFeatures(det_img, existing, d, allowed, left)) {
      Track tr;
      if (!cam_l_->liftNormalized(Eigen::Vector2d(p.x, p.y), &tr.norm)) continue;
      tr.id = next_id_++;
      tr.count = 1;
      tr.uv = p;
      next->push_back(tr);
      ++stats_.detected;
    }
    t.addTo(&timing_.detection_ms, &timing_.detection_cpu_ms);
  }
  if (detect_now) {
    last_detection_ns_ = stamp_ns;
    timing_.detected = true;
  }
}

}  // namespace feature_tracker
