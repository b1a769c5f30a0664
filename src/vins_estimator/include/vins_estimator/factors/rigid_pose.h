// A stored pose or extrinsic block p (3) + q (x, y, z, w) with its rotation matrix, as the visual factors use it.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace vins_estimator {

struct RigidPose {
  Eigen::Vector3d p;
  Eigen::Quaterniond q;
  Eigen::Matrix3d R;
  RigidPose() = default;
  explicit RigidPose(const double* x) : p(x[0], x[1], x[2]), q(x[6], x[3], x[4], x[5]), R(q.toRotationMatrix()) {}
};

}  // namespace vins_estimator
