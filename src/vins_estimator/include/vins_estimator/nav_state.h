// One navigation state of the body at a time (eq. 17 plus the stamp).
#pragma once

#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace vins_estimator {

struct NavState {
  int64_t t_ns = 0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();    // p_w_b [m]
  Eigen::Vector3d v = Eigen::Vector3d::Zero();    // v_w_b [m/s]
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero();  // accelerometer bias [m/s^2]
  Eigen::Vector3d b_g = Eigen::Vector3d::Zero();  // gyro bias [rad/s]
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();  // q_w_b
};

}  // namespace vins_estimator
