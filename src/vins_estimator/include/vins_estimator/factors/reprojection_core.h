// The residual chains of the visual factors (eqs. 24-27), shared by the factors of reprojection_factor.h and the
// time-offset factors of time_offset_factor.h. jacobians: one pointer per block of the named order (each may be
// null; the array itself null for residuals only). d_anchor (may be null, filled only when jacobians is given):
// d residual / d point in the anchor camera (pts_i / lambda), which the time offset moves (time_offset_factor.h).
// form: how the pose and extrinsic blocks' Jacobians are written (math_utils.h).
#pragma once

#include <Eigen/Core>

#include "vins_estimator/factors/reprojection_factor.h"
#include "vins_estimator/math_utils.h"

namespace vins_estimator {
namespace reprojection_core {

// left_i -> left_j. Blocks: pose_i, pose_j, ext_cam0, inv_depth.
bool mono(const RigidPose& Ti, const RigidPose& Tj, const RigidPose& Tbc, double lambda, const Eigen::Vector3d& pts_i,
          const Eigen::Vector3d& pts_j, double sqrt_info, double* residuals, double* const* jacobians,
          Eigen::Matrix<double, 2, 3>* d_anchor = nullptr, PoseJacobian form = PoseJacobian::kAmbient);
// left_i -> right_i. Blocks: ext_cam0, ext_cam1, inv_depth.
bool sameFrame(const RigidPose& Tbl, const RigidPose& Tbr, double lambda, const Eigen::Vector3d& pts_i,
               const Eigen::Vector3d& pts_j, double sqrt_info, double* residuals, double* const* jacobians,
               Eigen::Matrix<double, 2, 3>* d_anchor = nullptr, PoseJacobian form = PoseJacobian::kAmbient);
// left_i -> left_j (rows 0-1) and right_j (rows 2-3). Blocks: pose_i, pose_j, ext_cam0, ext_cam1, inv_depth.
bool pair(const RigidPose& Ti, const RigidPose& Tj, const RigidPose& Tbl, const RigidPose& Tbr, double lambda,
          const Eigen::Vector3d& pts_i, const Eigen::Vector3d& pts_l, const Eigen::Vector3d& pts_r, double sqrt_info,
          double* residuals, double* const* jacobians, Eigen::Matrix<double, 4, 3>* d_anchor = nullptr,
          PoseJacobian form = PoseJacobian::kAmbient);

}  // namespace reprojection_core
}  // namespace vins_estimator
