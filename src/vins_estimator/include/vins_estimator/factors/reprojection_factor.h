// Visual residuals (eqs. 24-27) on the normalized image plane, weighted by sqrt_info = focal / sigma_px.
// A landmark is anchored at its first left observation (frame i) with inverse depth lambda (eq. 16);
// pts_i_norm is that observation (x, y, 1), pts_j_norm the observation the residual compares with.
// Parameter blocks store poses/extrinsics as p (3) + q (x, y, z, w); ambient Jacobians: see pose_manifold.h.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <ceres/sized_cost_function.h>

#include "vins_estimator/factors/right_tangent_cost.h"
#include "vins_estimator/factors/rigid_pose.h"
#include "vins_estimator/math_utils.h"

namespace vins_estimator {

// T_b_c0 and T_b_c1 held fixed (estimate_extrinsic: false), for the *FixedExtFactor classes below.
struct FixedExtrinsics {
  RigidPose cam[2];
  void set(int c, const double* x) { cam[c] = RigidPose(x); }  // from the stored block
};

// left_i -> left_j. Blocks: pose_i (T_w_bi), pose_j (T_w_bj), ext_cam0 (T_b_c0), inv_depth.
class MonoReprojectionFactor : public ceres::SizedCostFunction<2, 7, 7, 7, 1>, public RightTangentCost {
 public:
  MonoReprojectionFactor(const Eigen::Vector3d& pts_i_norm, const Eigen::Vector3d& pts_j_norm, double sqrt_info);
  void set(const Eigen::Vector3d& pts_i_norm, const Eigen::Vector3d& pts_j_norm, double sqrt_info) {
    pts_i_ = pts_i_norm, pts_j_ = pts_j_norm, sqrt_info_ = sqrt_info;
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  bool evaluateRight(const RigidPose* const* poses, double const* const* parameters, double* residuals,
                     double** jacobians) const override;

 private:
  Eigen::Vector3d pts_i_, pts_j_;
  double sqrt_info_;
};

// left_i -> right_j (eq. 27), i != j. Blocks: pose_i, pose_j, ext_cam0 (T_b_c0), ext_cam1 (T_b_c1), inv_depth.
class StereoReprojectionFactor : public ceres::SizedCostFunction<2, 7, 7, 7, 7, 1> {
 public:
  StereoReprojectionFactor(const Eigen::Vector3d& pts_i_norm, const Eigen::Vector3d& pts_j_norm,
                           double sqrt_info);
  void set(const Eigen::Vector3d& pts_i_norm, const Eigen::Vector3d& pts_j_norm, double sqrt_info) {
    pts_i_ = pts_i_norm, pts_j_ = pts_j_norm, sqrt_info_ = sqrt_info;
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Eigen::Vector3d pts_i_, pts_j_;
  double sqrt_info_;
};

// left_i -> right_i (eq. 27 with i == j, the body pose cancels). Blocks: ext_cam0, ext_cam1, inv_depth.
class StereoSameFrameFactor : public ceres::SizedCostFunction<2, 7, 7, 1>, public RightTangentCost {
 public:
  StereoSameFrameFactor(const Eigen::Vector3d& pts_i_norm, const Eigen::Vector3d& pts_j_norm, double sqrt_info);
  void set(const Eigen::Vector3d& pts_i_norm, const Eigen::Vector3d& pts_j_norm, double sqrt_info) {
    pts_i_ = pts_i_norm, pts_j_ = pts_j_norm, sqrt_info_ = sqrt_info;
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  bool evaluateRight(const RigidPose* const* poses, double const* const* parameters, double* residuals,
                     double** jacobians) const override;

 private:
  Eigen::Vector3d pts_i_, pts_j_;
  double sqrt_info_;
};

// Observation j != i of one landmark with both images: left_i -> left_j (rows 0-1) stacked on left_i -> right_j
// (rows 2-3) in one residual block, so the solver handles half as many blocks and the Cauchy loss (eq. 19) acts on
// the pair. Residuals and Jacobians are those of the two factors above (factors_test checks it), with their shared
// chain computed once. Blocks: pose_i, pose_j, ext_cam0, ext_cam1, inv_depth.
class StereoPairFactor : public ceres::SizedCostFunction<4, 7, 7, 7, 7, 1>, public RightTangentCost {
 public:
  StereoPairFactor(const Eigen::Vector3d& pts_i_norm, const Eigen::Vector3d& pts_left_j_norm,
                   const Eigen::Vector3d& pts_right_j_norm, double sqrt_info);
  void set(const Eigen::Vector3d& pts_i_norm, const Eigen::Vector3d& pts_left_j_norm,
           const Eigen::Vector3d& pts_right_j_norm, double sqrt_info) {
    pts_i_ = pts_i_norm, pts_l_ = pts_left_j_norm, pts_r_ = pts_right_j_norm, sqrt_info_ = sqrt_info;
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  bool evaluateRight(const RigidPose* const* poses, double const* const* parameters, double* residuals,
                     double** jacobians) const override;

 private:
  Eigen::Vector3d pts_i_, pts_l_, pts_r_;
  double sqrt_info_;
};

// The factors above with the extrinsics held fixed: T_b_c0 and T_b_c1 are constants of the factor (read from a
// FixedExtrinsics that must outlive it) instead of parameter blocks, so the solver handles 3, 3 and 1 blocks per
// residual instead of 5, 4 and 3, and the extrinsic rotations are not rebuilt at every evaluation. Residuals and
// Jacobians are those of the factors above (factors_test).
// Blocks: pose_i, pose_j, inv_depth.
class StereoPairFixedExtFactor : public ceres::SizedCostFunction<4, 7, 7, 1>, public RightTangentCost {
 public:
  StereoPairFixedExtFactor(const Eigen::Vector3d& pts_i_norm, const Eigen::Vector3d& pts_left_j_norm,
                           const Eigen::Vector3d& pts_right_j_norm, double sqrt_info, const FixedExtrinsics* ext) {
    set(pts_i_norm, pts_left_j_norm, pts_right_j_norm, sqrt_info, ext);
  }
  void set(const Eigen::Vector3d& pts_i_norm, const Eigen::Vector3d& pts_left_j_norm,
           const Eigen::Vector3d& pts_right_j_norm, double sqrt_info, const FixedExtrinsics* ext) {
    pts_i_ = pts_i_norm, pts_l_ = pts_left_j_norm, pts_r_ = pts_right_j_norm, sqrt_info_ = sqrt_info, ext_ = ext;
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  bool evaluateRight(const RigidPose* const* poses, double const* const* parameters, double* residuals,
                     double** jacobians) const override;

 private:
  // Both paths: the poses given, the extrinsics the fixed ones.
  bool evaluate(const RigidPose& Ti, const RigidPose& Tj, double lambda, double* residuals, double** jacobians,
                PoseJacobian form) const;

  Eigen::Vector3d pts_i_, pts_l_, pts_r_;
  double sqrt_info_;
  const FixedExtrinsics* ext_;
};

// Members shared by the fixed-extrinsic factors with one target observation.
template <int kResiduals, int... kBlocks>
class OneTargetFixedExtFactor : public ceres::SizedCostFunction<kResiduals, kBlocks...> {
 public:
  OneTargetFixedExtFactor(const Eigen::Vector3d& pts_i_norm, const Eigen::Vector3d& pts_j_norm, double sqrt_info,
                          const FixedExtrinsics* ext) {
    set(pts_i_norm, pts_j_norm, sqrt_info, ext);
  }
  void set(const Eigen::Vector3d& pts_i_norm, const Eigen::Vector3d& pts_j_norm, double sqrt_info,
           const FixedExtrinsics* ext) {
    pts_i_ = pts_i_norm, pts_j_ = pts_j_norm, sqrt_info_ = sqrt_info, ext_ = ext;
  }

 protected:
  Eigen::Vector3d pts_i_, pts_j_;
  double sqrt_info_;
  const FixedExtrinsics* ext_;
};

// Blocks: pose_i, pose_j, inv_depth.
class MonoFixedExtFactor : public OneTargetFixedExtFactor<2, 7, 7, 1>, public RightTangentCost {
 public:
  using OneTargetFixedExtFactor::OneTargetFixedExtFactor;
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  bool evaluateRight(const RigidPose* const* poses, double const* const* parameters, double* residuals,
                     double** jacobians) const override;

 private:
  // Both paths: the poses given, the extrinsics the fixed ones.
  bool evaluate(const RigidPose& Ti, const RigidPose& Tj, double lambda, double* residuals, double** jacobians,
                PoseJacobian form) const;
};

// Blocks: inv_depth.
class StereoSameFrameFixedExtFactor : public OneTargetFixedExtFactor<2, 1>, public RightTangentCost {
 public:
  using OneTargetFixedExtFactor::OneTargetFixedExtFactor;
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  bool evaluateRight(const RigidPose* const* poses, double const* const* parameters, double* residuals,
                     double** jacobians) const override;
};

}  // namespace vins_estimator
