// PoseManifold (architecture.md) and the exact Jacobian of its Minus for the marginalization prior.
#include "vins_estimator/factors/pose_manifold.h"

#include <cmath>

namespace vins_estimator {

ceres::Manifold* makePoseManifold() { return new PoseManifold(); }

// EigenQuaternionManifold::Minus(y, x0) = atan2(|u|, w) / |u| * u with (w, u) = y (x) x0^-1.
Eigen::Matrix<double, 6, 7> poseMinusJacobian(const double* y, const double* x0) {
  Eigen::Matrix<double, 6, 7> J = Eigen::Matrix<double, 6, 7>::Zero();
  J.topLeftCorner<3, 3>().setIdentity();

  const Eigen::Map<const Eigen::Quaterniond> qy(y + 3), qx(x0 + 3);
  const Eigen::Quaterniond z = qy * qx.conjugate();
  const Eigen::Vector3d u = z.vec();
  const double w = z.w(), n = u.norm(), s = n * n + w * w;
  // d delta / d (u, w)
  Eigen::Matrix<double, 3, 4> d_delta_d_z;  // columns u_x, u_y, u_z, w
  if (n > 1e-8) {
    const double theta = std::atan2(n, w);
    const double f = theta / n;                          // delta = f(n, w) u
    const double df_dn = (w / s * n - theta) / (n * n);  // d f / d n
    d_delta_d_z.leftCols<3>() = f * Eigen::Matrix3d::Identity() + df_dn / n * u * u.transpose();
    d_delta_d_z.col(3) = -u / s;  // d theta/dw = -n / s, times u / n
  } else {
    // theta / n -> 1 / w and the second-order terms vanish.
    d_delta_d_z.leftCols<3>() = Eigen::Matrix3d::Identity() / w;
    d_delta_d_z.col(3) = -u / s;
  }
  // z = y (x) c with c = x0^-1: z is linear in y; in (x, y, z, w) memory order.
  const Eigen::Quaterniond c = qx.conjugate();
  Eigen::Matrix4d d_z_d_y;  // rows/cols in (x, y, z, w)
  // z = [c]_R y;   [c]_R acting on (x, y, z, w)
  d_z_d_y << c.w(), c.z(), -c.y(), c.x(),
             -c.z(), c.w(), c.x(), c.y(),
             c.y(), -c.x(), c.w(), c.z(),
             -c.x(), -c.y(), -c.z(), c.w();
  J.block<3, 4>(3, 3) = d_delta_d_z * d_z_d_y;
  return J;
}

}  // namespace vins_estimator
