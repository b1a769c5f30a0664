// The analytic trajectory of the IMU gtests (preintegration, propagation): Lissajous position and ZYX Euler
// attitude with closed-form derivatives (rates ~1-2 rad/s), and what a noise-free, unbiased IMU measures on it.
#pragma once

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "vins_estimator/math_utils.h"

namespace vins_test {

const Eigen::Vector3d kGravity(0, 0, 9.81);  // W g of eq. 20

struct Truth {
  Eigen::Vector3d p, v, a, omega_b;
  Eigen::Quaterniond q;
};

inline Truth truthAt(double t) {
  Truth s;
  s.p = {2.0 * std::sin(1.3 * t), 1.5 * std::cos(0.9 * t), 0.5 * std::sin(2.1 * t)};
  s.v = {2.6 * std::cos(1.3 * t), -1.35 * std::sin(0.9 * t), 1.05 * std::cos(2.1 * t)};
  s.a = {-3.38 * std::sin(1.3 * t), -1.215 * std::cos(0.9 * t), -2.205 * std::sin(2.1 * t)};
  const double y = 0.8 * std::sin(1.1 * t), dy = 0.88 * std::cos(1.1 * t);
  const double p = 0.3 * std::sin(1.7 * t), dp = 0.51 * std::cos(1.7 * t);
  const double r = 0.4 * std::sin(2.3 * t), dr = 0.92 * std::cos(2.3 * t);
  s.q = Eigen::Quaterniond(vins_estimator::rotationFromYawPitchRoll(Eigen::Vector3d(y, p, r)));
  s.omega_b = {dr - std::sin(p) * dy, std::cos(r) * dp + std::sin(r) * std::cos(p) * dy,
               -std::sin(r) * dp + std::cos(r) * std::cos(p) * dy};
  return s;
}

// Specific force and body rate of a noise-free, unbiased IMU.
inline Eigen::Vector3d trueAccAt(double t) {
  const Truth s = truthAt(t);
  return s.q.inverse() * (s.a + kGravity);
}
inline Eigen::Vector3d trueGyrAt(double t) { return truthAt(t).omega_b; }

}  // namespace vins_test
