// Manifold of the 7-dim pose and extrinsic blocks: p (3) + q (x, y, z, w) (architecture.md).
//
// Jacobian convention (chosen for all factors of this package): the factors give TRUE ambient Jacobians with
// respect to the 7 stored numbers. The rotation part is computed for a right perturbation q (x) Exp(dtheta)
// and mapped to the 4 quaternion coefficients with quatAmbientRotJacobian() (math_utils.h). Ceres then
// multiplies by the manifold's PlusJacobian, so any Manifold with a correct PlusJacobian works; we use the
// real ceres::EigenQuaternionManifold. Tests perturb in the 6-dim tangent space through this manifold.
#pragma once

#include <memory>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <ceres/manifold.h>
#include <ceres/product_manifold.h>

namespace vins_estimator {

using PoseManifold = ceres::ProductManifold<ceres::EuclideanManifold<3>, ceres::EigenQuaternionManifold>;

// A new manifold; the caller (or the ceres::Problem it is handed to) owns it. One instance may be shared by
// several parameter blocks of one Problem.
ceres::Manifold* makePoseManifold();

// d Minus(y, x0) / d y (6x7 ambient Jacobian, at y) for PoseManifold: used by the marginalization prior.
Eigen::Matrix<double, 6, 7> poseMinusJacobian(const double* y, const double* x0);

}  // namespace vins_estimator
