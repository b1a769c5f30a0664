// Window landmarks: observations, eq. 15 triangulation, outliers, parallax keyframe choice.
#include "vins_estimator/feature_manager.h"

#include <cmath>

namespace vins_estimator {

bool FeatureManager::addFrame(int frame_index, const vins_core::FeatureFrame& f) {
  last_track_num_ = 0;
  for (const auto& fp : f.features) {
    if (!fp.left_norm.allFinite() || (fp.has_right && !fp.right_norm.allFinite())) continue;
    FeatureObservation o;
    o.left = Eigen::Vector3d(fp.left_norm.x(), fp.left_norm.y(), 1.0);
    o.has_right = fp.has_right;
    o.right = Eigen::Vector3d(fp.right_norm.x(), fp.right_norm.y(), 1.0);
    if (fp.left_velocity.allFinite()) o.velocity = fp.left_velocity;
    auto it = landmarks_.find(fp.id);
    if (it != landmarks_.end() && it->second.endFrame() == frame_index - 1) {
      it->second.obs.push_back(o);
      ++last_track_num_;
      continue;
    }
    // New track, or an id whose track broke (not contiguous in the window): start it afresh here.
    Landmark lm;
    lm.id = fp.id;
    lm.start_frame = frame_index;
    lm.obs.push_back(o);
    landmarks_[fp.id] = lm;
  }
  last_parallax_px_ = 0.0;
  if (frame_index < 2 || last_track_num_ < opt_.min_tracked_for_keyframe) return true;
  // Average parallax between frames frame_index-2 and frame_index-1 over landmarks seen in both (VINS-Mono):
  // the second newest is kept only if the newest already moved enough from it.
  double sum = 0.0;
  int n = 0;
  for (const auto& kv : landmarks_) {
    const Landmark& lm = kv.second;
    if (lm.start_frame <= frame_index - 2 && lm.endFrame() >= frame_index - 1) {
      const Eigen::Vector3d& a = lm.obs[frame_index - 2 - lm.start_frame].left;
      const Eigen::Vector3d& b = lm.obs[frame_index - 1 - lm.start_frame].left;
      sum += (a.head<2>() - b.head<2>()).norm();
      ++n;
    }
  }
  if (n == 0) return true;
  last_parallax_px_ = sum / n * opt_.focal;
  return last_parallax_px_ >= opt_.keyframe_parallax_px;
}

int FeatureManager::triangulate(const WindowPoses& poses) {
  int count = 0;
  for (auto& kv : landmarks_) {
    Landmark& lm = kv.second;
    if (lm.triangulated) continue;
    std::vector<TriangulationView> views;
    views.reserve(2 * lm.obs.size());
    for (size_t k = 0; k < lm.obs.size(); ++k) {
      const int f = lm.start_frame + static_cast<int>(k);
      views.push_back({projectionMatrix(poses.R_w_c(f, 0), poses.p_w_c(f, 0)), lm.obs[k].left.head<2>()});
      if (lm.obs[k].has_right)
        views.push_back({projectionMatrix(poses.R_w_c(f, 1), poses.p_w_c(f, 1)), lm.obs[k].right.head<2>()});
    }
    Eigen::Vector3d X;
    if (triangulateChecked(views, opt_.checks, &X) != TriangulationStatus::kOk) continue;
    const int a = lm.start_frame;
    const Eigen::Vector3d p_c = poses.R_w_c(a, 0).transpose() * (X - poses.p_w_c(a, 0));
    lm.inv_depth = 1.0 / p_c.z();
    lm.triangulated = true;
    ++count;
  }
  return count;
}

void FeatureManager::clearDepths() {
  for (auto& kv : landmarks_) {
    kv.second.triangulated = false;
    kv.second.inv_depth = -1.0;
  }
}

Eigen::Vector3d FeatureManager::worldPoint(const Landmark& lm, const WindowPoses& poses) const {
  const int a = lm.start_frame;
  return poses.R_w_c(a, 0) * (lm.obs[0].left / lm.inv_depth) + poses.p_w_c(a, 0);
}

CameraPoses::CameraPoses(const WindowPoses& w) {
  for (int cam = 0; cam < 2; ++cam) {
    R_[cam].reserve(w.R.size());
    p_[cam].reserve(w.R.size());
    for (size_t k = 0; k < w.R.size(); ++k) {
      R_[cam].push_back(w.R_w_c(static_cast<int>(k), cam));
      p_[cam].push_back(w.p_w_c(static_cast<int>(k), cam));
    }
  }
}

std::vector<double> FeatureManager::reprojectionErrorsPx(const Landmark& lm, const CameraPoses& poses,
                                                         const ObservationShift& shift) const {
  std::vector<double> err;
  if (!lm.triangulated) return err;
  err.reserve(2 * lm.obs.size());
  auto moved = [&](size_t k) { return shift ? shift(lm, k) : Eigen::Vector2d::Zero(); };
  const Eigen::Vector2d d0 = moved(0);
  const Eigen::Vector3d anchor(lm.obs[0].left.x() - d0.x(), lm.obs[0].left.y() - d0.y(), 1.0);
  const int a = lm.start_frame;
  const Eigen::Vector3d X = poses.R_w_c(a, 0) * (anchor / lm.inv_depth) + poses.p_w_c(a, 0);
  auto one = [&](int f, int cam, const Eigen::Vector3d& z, const Eigen::Vector2d& d) {
    const Eigen::Vector3d p_c = poses.R_w_c(f, cam).transpose() * (X - poses.p_w_c(f, cam));
    err.push_back(p_c.z() <= 0 ? 1e9 : (p_c.head<2>() / p_c.z() - z.head<2>() + d).norm() * opt_.focal);
  };
  for (size_t k = 0; k < lm.obs.size(); ++k) {
    const int f = lm.start_frame + static_cast<int>(k);
    const Eigen::Vector2d d = k == 0 ? d0 : moved(k);
    if (k > 0) one(f, 0, lm.obs[k].left, d);
    if (lm.obs[k].has_right) one(f, 1, lm.obs[k].right, d);
  }
  return err;
}

int FeatureManager::removeOutliers(const WindowPoses& poses, const ObservationShift& shift) {
  int removed = 0;
  const CameraPoses cams(poses);
  for (auto it = landmarks_.begin(); it != landmarks_.end();) {
    const std::vector<double> e = reprojectionErrorsPx(it->second, cams, shift);
    double mean = 0.0;
    for (double v : e) mean += v;
    if (!e.empty() && mean / e.size() > opt_.outlier_reproj_px) {
      it = landmarks_.erase(it);
      ++removed;
    } else {
      ++it;
    }
  }
  return removed;
}

int FeatureManager::removeInvalidDepths() {
  int removed = 0;
  for (auto it = landmarks_.begin(); it != landmarks_.end();) {
    const Landmark& lm = it->second;
    const bool bad = lm.triangulated && (!std::isfinite(lm.inv_depth) || lm.inv_depth <= 0.0 ||
                                         1.0 / lm.inv_depth < 0.5 * opt_.checks.min_depth ||
                                         1.0 / lm.inv_depth > 2.0 * opt_.checks.max_depth);
    if (bad) {
      it = landmarks_.erase(it);
      ++removed;
    } else {
      ++it;
    }
  }
  return removed;
}

void FeatureManager::removeOldest(const WindowPoses* poses_before) {
  for (auto it = landmarks_.begin(); it != landmarks_.end();) {
    Landmark& lm = it->second;
    if (lm.start_frame > 0) {
      --lm.start_frame;
      ++it;
      continue;
    }
    if (lm.obs.size() <= 1) {
      it = landmarks_.erase(it);
      continue;
    }
    if (lm.triangulated && poses_before) {
      // Move the anchor to the next frame: same world point, depth in the new anchor's left camera.
      const Eigen::Vector3d X = worldPoint(lm, *poses_before);
      const Eigen::Vector3d p_c = poses_before->R_w_c(1, 0).transpose() * (X - poses_before->p_w_c(1, 0));
      lm.obs.erase(lm.obs.begin());
      if (p_c.z() > opt_.checks.min_depth) {
        lm.inv_depth = 1.0 / p_c.z();
      } else {
        lm.triangulated = false;
        lm.inv_depth = -1.0;
      }
    } else {
      lm.obs.erase(lm.obs.begin());
      lm.triangulated = false;
      lm.inv_depth = -1.0;
    }
    ++it;
  }
}

void FeatureManager::removeFrame(int frame_index) {
  for (auto it = landmarks_.begin(); it != landmarks_.end();) {
    Landmark& lm = it->second;
    if (lm.start_frame > frame_index) {
      --lm.start_frame;
    } else if (lm.endFrame() >= frame_index) {
      if (lm.start_frame == frame_index) {
        // The anchor itself goes: its depth is no longer defined (the next observation takes over).
        lm.triangulated = false;
        lm.inv_depth = -1.0;
      }
      lm.obs.erase(lm.obs.begin() + (frame_index - lm.start_frame));
      if (lm.obs.empty()) {
        it = landmarks_.erase(it);
        continue;
      }
    }
    ++it;
  }
}

int FeatureManager::usableIn(const vins_core::FeatureFrame& f, int newest) const {
  int n = 0;
  for (const auto& fp : f.features) {
    if (fp.has_right) {
      ++n;
      continue;
    }
    const auto it = landmarks_.find(fp.id);
    if (it != landmarks_.end() && it->second.triangulated && it->second.endFrame() == newest) ++n;
  }
  return n;
}

int FeatureManager::trackedIn(int frame_index) const {
  int n = 0;
  for (const auto& kv : landmarks_)
    if (kv.second.triangulated && kv.second.start_frame <= frame_index && kv.second.endFrame() >= frame_index) ++n;
  return n;
}

}  // namespace vins_estimator
