// Marginal covariance of the newest state of the window (issue 12 item 4): the window's factors linearized at the
// local BA's solution (H = J^T J, the marginalization machinery of eq. 18), the inverse depths Schur-complemented
// out, the gauge fixed, and the small block of the newest pose and speed-bias taken from the inverse.
//
// Meaning (the gauge): position and yaw are unobservable (4 DOF). The prior r_M carries no absolute position or
// yaw, so the window's information says nothing about where the whole window sits; the gauge anchor
// (gauge_anchor.h) pins it by moving the solved window back onto the oldest frame's position and yaw. The
// covariance is therefore conditioned on the oldest frame's position and yaw (those 4 tangent directions removed
// before the inversion) and expressed in the world frame: it is the uncertainty of the newest state relative to
// the oldest frame of the window, roll and pitch absolute (gravity). Drift accumulated before the window is not
// in it: that grows without bound and no window can hold it.
#pragma once

#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <ceres/problem.h>

namespace vins_estimator {

// Error state of one frame: [p (3), theta (3), v (3), b_a (3), b_g (3)], world frame for p, theta and v.
// theta is the rotation error about the WORLD axes: R_est = Exp(theta) R_true [rad] (the ROS convention of
// nav_msgs/Odometry: rotation about the fixed X, Y, Z axes of the header frame).
struct StateCovariance {
  static constexpr int kP = 0, kTheta = 3, kV = 6, kBa = 9, kBg = 12, kDim = 15;
  bool valid = false;
  Eigen::Matrix<double, kDim, kDim> P = Eigen::Matrix<double, kDim, kDim>::Zero();
  // The gauge it is conditioned on: the window's oldest frame, its stamp and current (anchored) pose, so that a
  // reader can form the error the covariance describes (truth aligned in position and yaw at this frame).
  int64_t anchor_stamp_ns = 0;
  Eigen::Vector3d anchor_p = Eigen::Vector3d::Zero();
  Eigen::Quaterniond anchor_q = Eigen::Quaterniond::Identity();

  // The same covariance after the window is rotated by R in the world frame (the gauge anchor's dR: p, v and
  // the world-frame theta turn with it; the biases are body-frame quantities).
  StateCovariance rotated(const Eigen::Matrix3d& R) const;
  // 6x6 row-major of nav_msgs/Odometry pose.covariance: [x y z rotX rotY rotZ] (rotation about world axes).
  Eigen::Matrix<double, 6, 6> poseBlock() const;
};

// The covariance of the newest state from every residual block of the solved `problem`. oldest_pose: the
// oldest frame's pose block (the gauge; when the problem holds it constant, the covariance is conditioned on its
// whole pose); newest_pose, newest_speed_bias: the blocks of the newest frame. Invalid (valid = false) when the
// information is not positive definite or not finite.
StateCovariance newestStateCovariance(const ceres::Problem& problem, double* oldest_pose, double* newest_pose,
                                      double* newest_speed_bias);

}  // namespace vins_estimator
