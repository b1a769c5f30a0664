// Landmarks of the sliding window (paper 2.2): left/right observations in every window frame, inverse depth
// anchored at the first left observation (eq. 16's lambda), DLT triangulation (eq. 15), outlier removal after each
// solve and the keyframe decision by parallax and tracked count (VINS-Mono style).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <map>
#include <vector>

#include "vins_core/feature_frame.h"
#include "vins_estimator/triangulation.h"

namespace vins_estimator {

struct FeatureObservation {
  Eigen::Vector3d left = Eigen::Vector3d::UnitZ();   // normalized (x, y, 1)
  bool has_right = false;
  Eigen::Vector3d right = Eigen::Vector3d::UnitZ();
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();  // left normalized-plane velocity [1/s] (time offset)
};

struct Landmark {
  int id = -1;
  int start_frame = 0;                   // window index of obs[0] (the anchor)
  std::vector<FeatureObservation> obs;   // one per consecutive window frame from start_frame
  double inv_depth = -1.0;               // lambda of eq. 16 in the anchor left camera; valid when triangulated
  bool triangulated = false;
  int endFrame() const { return start_frame + static_cast<int>(obs.size()) - 1; }
};

// Body poses of the window frames (R_w_b, p_w_b) and both extrinsics (T_b_c0, T_b_c1).
struct WindowPoses {
  std::vector<Eigen::Matrix3d> R;
  std::vector<Eigen::Vector3d> p;
  Eigen::Matrix3d R_b_c[2];
  Eigen::Vector3d p_b_c[2];
  // Camera `cam` of frame k in the world.
  Eigen::Matrix3d R_w_c(int k, int cam) const { return R[k] * R_b_c[cam]; }
  Eigen::Vector3d p_w_c(int k, int cam) const { return R[k] * p_b_c[cam] + p[k]; }
};

// WindowPoses' camera poses computed once per frame (the same products, so the same values): for loops over
// every observation of the window, which would otherwise multiply R_k R_b_c again for each.
class CameraPoses {
 public:
  CameraPoses() = default;
  explicit CameraPoses(const WindowPoses& w);
  const Eigen::Matrix3d& R_w_c(int k, int cam) const { return R_[cam][k]; }
  const Eigen::Vector3d& p_w_c(int k, int cam) const { return p_[cam][k]; }

 private:
  std::vector<Eigen::Matrix3d> R_[2];
  std::vector<Eigen::Vector3d> p_[2];
};

// What observation o of a landmark moved between its frame's state time and the image's (td x its image velocity,
// time_offset.h), on the normalized plane; subtracted before the reprojection check. Empty: no shift.
using ObservationShift = std::function<Eigen::Vector2d(const Landmark& lm, size_t o)>;

struct FeatureManagerOptions {
  double focal = 460.0;               // [px], converts pixel thresholds to the normalized plane
  double keyframe_parallax_px = 10.0;
  int min_tracked_for_keyframe = 20;
  TriangulationChecks checks;
  double outlier_reproj_px = 3.0;     // mean reprojection error above which a landmark is removed after a solve
};

class FeatureManager {
 public:
  explicit FeatureManager(const FeatureManagerOptions& o) : opt_(o) {}

  // Adds the observations of window frame `frame_index`; returns whether it is a keyframe: too few tracked
  // features, or average parallax between the two frames before it of at least keyframe_parallax px.
  bool addFrame(int frame_index, const vins_core::FeatureFrame& f);
  double lastParallaxPx() const { return last_parallax_px_; }
  int lastTrackedCount() const { return last_track_num_; }

  // Triangulates every landmark without a depth over all its left and right observations (eq. 15).
  // Returns how many were triangulated.
  int triangulate(const WindowPoses& poses);
  // Forgets every depth (after initialization or re-anchoring the window).
  void clearDepths();

  // Reprojection error [px] of every observation of a triangulated landmark (left and right).
  std::vector<double> reprojectionErrorsPx(const Landmark& lm, const CameraPoses& cams,
                                          const ObservationShift& shift = {}) const;
  // Removes triangulated landmarks whose mean reprojection error exceeds outlier_reproj_px; returns the count.
  // shift: the observations as the local BA saw them (with a time offset td); unshifted, a fast feature's td x
  // velocity counts as error and removing those biased td towards 0 (15 ms -> 12.6 ms in estimator_test).
  int removeOutliers(const WindowPoses& poses, const ObservationShift& shift = {});
  // Removes landmarks whose depth became invalid (non-finite or outside the depth range after a solve).
  int removeInvalidDepths();

  // Sliding window. removeOldest re-anchors the depths of landmarks first seen in frame 0 to their next frame,
  // using the poses before the slide (nullptr: drop those depths instead).
  void removeOldest(const WindowPoses* poses_before);
  void removeFrame(int frame_index);  // any frame but the oldest (the second newest in practice)
  void reset() { landmarks_.clear(); }

  Eigen::Vector3d worldPoint(const Landmark& lm, const WindowPoses& poses) const;
  // Features of a new frame that would keep the window tracked: a right observation (triangulable in the frame)
  // or the continuation of a triangulated landmark seen in window frame `newest`.
  int usableIn(const vins_core::FeatureFrame& f, int newest) const;
  // Landmarks observed in `frame_index` that have a depth.
  int trackedIn(int frame_index) const;

  std::map<int, Landmark>& landmarks() { return landmarks_; }
  const std::map<int, Landmark>& landmarks() const { return landmarks_; }
  const FeatureManagerOptions& options() const { return opt_; }

 private:
  FeatureManagerOptions opt_;
  std::map<int, Landmark> landmarks_;  // ordered: deterministic problem construction
  double last_parallax_px_ = 0.0;
  int last_track_num_ = 0;
};

}  // namespace vins_estimator
