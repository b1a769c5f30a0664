// IMU types shared by the front end (gyro for the eq. 1-3 prediction) and the back end (preintegration, eqs. 21-23).
#pragma once

#include <cstdint>

#include <Eigen/Core>

namespace vins_core {

// Continuous-time noise densities and random walks (the config's acc_n, gyr_n, acc_w, gyr_w) and |g|.
struct ImuNoise {
  double rate_hz = 200, acc_n = 0, gyr_n = 0, acc_w = 0, gyr_w = 0, g_norm = 9.81;
};

// One raw IMU sample (body frame): accelerometer [m/s^2] and gyro [rad/s].
struct ImuSample {
  int64_t t_ns = 0;
  Eigen::Vector3d acc = Eigen::Vector3d::Zero(), gyr = Eigen::Vector3d::Zero();
};

}  // namespace vins_core
