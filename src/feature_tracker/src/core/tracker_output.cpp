// Bookkeeping and output of StereoTracker: where the right camera sees the left image, tracks that stay mono
// retired, the FeatureFrame of this pair (velocities on the normalized plane), and what the next frame keeps.
#include <utility>

#include "feature_tracker/tracker.h"

namespace feature_tracker {

// Learn where the right camera sees the left image; count the frames each track has gone without a right match.
void StereoTracker::updateStereoBookkeeping(std::vector<Track>* next) {
  for (Track& t : *next) {
    coverage_.update(t.uv, t.has_right);
    t.mono_frames = t.has_right ? 0 : t.mono_frames + 1;
  }
}

// The frame's features; the tracks kept for the next frame become tracks_.
vins_core::FeatureFrame StereoTracker::output(int64_t stamp_ns, const FrameTracks& f) {
  vins_core::FeatureFrame frame;
  frame.stamp_ns = stamp_ns;
  frame.features.reserve(f.next.size());
  const double dt = prev_stamp_ >= 0 ? 1e-9 * static_cast<double>(stamp_ns - prev_stamp_) : 0.0;
  std::vector<Track> kept;
  kept.reserve(f.next.size());
  for (size_t i = 0; i < f.next.size(); ++i) {
    const Track& t = f.next[i];
    if (cfg_.max_mono_frames > 0 && t.mono_frames >= cfg_.max_mono_frames) {
      ++stats_.dropped_mono;
      continue;
    }
    kept.push_back(t);
    vins_core::FeaturePoint p;
    p.id = t.id;
    p.left_norm = t.norm;
    p.left_uv = Eigen::Vector2d(t.uv.x, t.uv.y);
    if (i < f.num_tracked && dt > 0) p.left_velocity = (t.norm - f.prev_of[i].norm).head<2>() / dt;
    p.has_right = t.has_right;
    if (t.has_right) {
      p.right_norm = t.right_norm;
      p.right_uv = Eigen::Vector2d(t.right_uv.x, t.right_uv.y);
      ++stats_.stereo_matched;
      stats_.epipolar_px.push_back(stereo_.epipolar().distancePx(t.norm, t.right_norm));
    }
    p.track_count = t.count;
    frame.features.push_back(p);
  }
  tracks_ = std::move(kept);
  return frame;
}

void StereoTracker::finishFrame(int64_t stamp_ns, const cv::Mat& left_in, const cv::Mat& right_in) {
  std::swap(prev_left_pyr_, left_pyr_);  // next frame builds into the older buffers
  prev_stamp_ = stamp_ns;
  // The next interval starts at stamp + td; keep 0.1 s more (the largest td) in case td moves before then.
  predictor_.discardBefore(stamp_ns + td_ns_ - 100'000'000);
  // For drawDebug(): level 0 of each pyramid is already a copy (buildOpticalFlowPyramid pads it), so the caller may
  // reuse its buffers; copy only if the pyramid adopted the caller's buffer. The right one is gain-compensated.
  // The views stay valid until the next track() rebuilds these pyramids in place.
  auto own = [](const cv::Mat& level0, const cv::Mat& caller) {
    return level0.datastart == caller.datastart ? level0.clone() : level0;
  };
  left_img_ = own(prev_left_pyr_[0], left_in);
  right_img_ = own(right_pyr_[0], right_in);
}

}  // namespace feature_tracker
