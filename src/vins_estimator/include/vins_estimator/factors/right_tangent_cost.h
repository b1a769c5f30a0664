// The visual factors' path for the window solver (window_system.h), which evaluates them ~4,700 times per update:
// the pose blocks arrive as RigidPose (rotation matrices built once per block and evaluation, not twice per
// residual), and a 7-dim block's Jacobian is written as the R x 6 row-major [d r / d p, d r / d theta] of the
// right perturbation q (x) Exp(theta), which the solver maps to its manifold's tangent with one 3x3 per block,
// instead of Ceres' R x 7 ambient Jacobian that it would multiply by the PlusJacobian again. Residuals, and the
// Jacobians of the other blocks, are Evaluate's (factors_test checks both against each other).
#pragma once

#include "vins_estimator/factors/rigid_pose.h"

namespace vins_estimator {

class RightTangentCost {
 public:
  // poses[k]: parameter block k as a RigidPose (7-dim blocks; null for the others); parameters, residuals and
  // jacobians (null, or per block null) as in ceres::CostFunction::Evaluate.
  virtual bool evaluateRight(const RigidPose* const* poses, double const* const* parameters, double* residuals,
                             double** jacobians) const = 0;

 protected:
  ~RightTangentCost() = default;
};

// The fast path of a cost for BaProblem and WindowSystem: itself if it has one (overload resolution picks the
// base-class conversion over the one to void*), null otherwise.
inline const RightTangentCost* rightTangentOf(const RightTangentCost* cost) { return cost; }
inline const RightTangentCost* rightTangentOf(const void*) { return nullptr; }

}  // namespace vins_estimator
