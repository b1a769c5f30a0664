// The visual residuals of eqs. 24-27 with the camera-IMU time offset td as a parameter block (estimate_td).
// Convention: camera stamp + td = IMU time. A window frame k is re-stamped when it enters the window by the td_k
// of that moment (its states and IMU interval at stamp + td_k, estimator.cpp), but its image was taken at stamp + td;
// a feature moving with image-plane velocity v was at pts - (td - td_k) * v at the state's time. So every
// observation is shifted along its velocity before the residual, as VINS-Fusion's projectionTwoFrameOneCamFactor
// does. The right observation uses the left track's velocity: the rectified-parallel pair sees a point move alike
// up to baseline / depth.
#pragma once

#include <Eigen/Core>
#include <ceres/cost_function.h>

#include "vins_estimator/factors/reprojection_factor.h"
#include "vins_estimator/math_utils.h"

namespace vins_estimator {

// The observation at the state's time: pts - td * velocity (velocity on the normalized plane [1/s]).
inline Eigen::Vector3d shiftByTd(const Eigen::Vector3d& pts, const Eigen::Vector2d& velocity, double td) {
  return Eigen::Vector3d(pts.x() - td * velocity.x(), pts.y() - td * velocity.y(), 1.0);
}

// One visual residual's measurements: the anchor (left, frame i) and the targets in frame j, each with velocity.
struct TdObservation {
  Eigen::Vector3d pts_i, pts_l, pts_r;  // normalized (x, y, 1): anchor, left target, right target
  Eigen::Vector2d vel_i, vel_j;         // image-plane velocities of the anchor and of frame j's observation
  double td_i = 0.0, td_j = 0.0;        // the td frames i and j were re-stamped by
};

// kMono: left_i -> left_j, kPair: left_i -> left_j and right_j (StereoPairFactor), kSameFrame: left_i -> right_i.
enum class VisualKind { kMono, kPair, kSameFrame };

// Blocks in order: pose_i, pose_j (not kSameFrame); ext_cam0, ext_cam1 (kMono: ext_cam0 only; none when ext is
// given: the fixed extrinsics of estimate_extrinsic false); inv_depth; td (1). Residuals: 2, or 4 for kPair.
class TimeOffsetFactor : public ceres::CostFunction, public RightTangentCost {
 public:
  TimeOffsetFactor(VisualKind kind, const TdObservation& obs, double sqrt_info, const FixedExtrinsics* ext) {
    set(kind, obs, sqrt_info, ext);
  }
  void set(VisualKind kind, const TdObservation& obs, double sqrt_info, const FixedExtrinsics* ext);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  bool evaluateRight(const RigidPose* const* poses, double const* const* parameters, double* residuals,
                     double** jacobians) const override;

 private:
  // poses: null (Evaluate: built from the parameters) or evaluateRight's.
  bool evaluate(const RigidPose* const* poses, double const* const* parameters, double* residuals, double** jacobians,
                PoseJacobian form) const;

  VisualKind kind_ = VisualKind::kMono;
  TdObservation obs_;
  double sqrt_info_ = 1.0;
  const FixedExtrinsics* ext_ = nullptr;
};

}  // namespace vins_estimator
