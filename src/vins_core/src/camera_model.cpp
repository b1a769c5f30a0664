#include "vins_core/camera_model.h"

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>

namespace vins_core {

bool CameraModel::liftNormalized(const Eigen::Vector2d& uv, Eigen::Vector3d* xy1) const {
  const Eigen::Vector3d ray = liftRay(uv);
  if (ray.z() < 1e-6) return false;
  *xy1 = ray / ray.z();
  return true;
}

Eigen::Vector2d CameraModel::projectNormalized(const Eigen::Vector2d& xy, Eigen::Matrix2d* d_uv_d_xy) const {
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 3> J;
  project(Eigen::Vector3d(xy.x(), xy.y(), 1.0), &uv, d_uv_d_xy ? &J : nullptr);
  // At z = 1, d(uv)/d(x, y) equals the first two columns of d(uv)/d(p).
  if (d_uv_d_xy) *d_uv_d_xy = J.leftCols<2>();
  return uv;
}

// ---- pinhole + radial-tangential ----

Eigen::Vector2d PinholeRadtanCamera::distort(const Eigen::Vector2d& xy, Eigen::Matrix2d* J) const {
  const double k1 = calib_.dist[0], k2 = calib_.dist[1], p1 = calib_.dist[2], p2 = calib_.dist[3];
  const double x = xy.x(), y = xy.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + k1 * r2 + k2 * r2 * r2;
  Eigen::Vector2d d(x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
                    y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y);
  if (J) {
    const double dr_dr2 = k1 + 2.0 * k2 * r2;  // d radial / d r2
    const double drad_dx = dr_dr2 * 2.0 * x, drad_dy = dr_dr2 * 2.0 * y;
    (*J)(0, 0) = radial + x * drad_dx + 2.0 * p1 * y + 6.0 * p2 * x;
    (*J)(0, 1) = x * drad_dy + 2.0 * p1 * x + 2.0 * p2 * y;
    (*J)(1, 0) = y * drad_dx + 2.0 * p1 * x + 2.0 * p2 * y;
    (*J)(1, 1) = radial + y * drad_dy + 6.0 * p1 * y + 2.0 * p2 * x;
  }
  return d;
}

Eigen::Vector3d PinholeRadtanCamera::liftRay(const Eigen::Vector2d& uv) const {
  const Eigen::Vector2d xd((uv.x() - calib_.cx) / calib_.fx, (uv.y() - calib_.cy) / calib_.fy);
  // Gauss-Newton on distort(x) = xd, started at xd; converges to machine precision in a few steps because the
  // distortion is close to the identity. (cv::undistortPoints' fixed-point scheme stops at ~1e-3 px in corners.)
  Eigen::Vector2d x = xd;
  for (int it = 0; it < 30; ++it) {
    Eigen::Matrix2d J;
    const Eigen::Vector2d r = distort(x, &J) - xd;
    const Eigen::Vector2d step = J.partialPivLu().solve(r);
    x -= step;
    if (step.squaredNorm() < 1e-28) break;
  }
  return Eigen::Vector3d(x.x(), x.y(), 1.0).normalized();
}

bool PinholeRadtanCamera::project(const Eigen::Vector3d& p, Eigen::Vector2d* uv,
                                  Eigen::Matrix<double, 2, 3>* d_uv_d_p) const {
  if (p.z() < 1e-9) return false;
  const double iz = 1.0 / p.z();
  const Eigen::Vector2d xy(p.x() * iz, p.y() * iz);
  Eigen::Matrix2d J_dist;
  const Eigen::Vector2d d = distort(xy, d_uv_d_p ? &J_dist : nullptr);
  *uv = Eigen::Vector2d(calib_.fx * d.x() + calib_.cx, calib_.fy * d.y() + calib_.cy);
  if (d_uv_d_p) {
    Eigen::Matrix<double, 2, 3> J_xy;
    J_xy << iz, 0.0, -p.x() * iz * iz, 0.0, iz, -p.y() * iz * iz;
    const Eigen::Matrix2d K = Eigen::Vector2d(calib_.fx, calib_.fy).asDiagonal();
    *d_uv_d_p = K * J_dist * J_xy;
  }
  return true;
}

// ---- equidistant (Kannala-Brandt): theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8) ----

namespace {
double thetaD(const std::array<double, 4>& k, double th, double* d_thd_d_th) {
  const double t2 = th * th, t4 = t2 * t2, t6 = t4 * t2, t8 = t4 * t4;
  if (d_thd_d_th) *d_thd_d_th = 1.0 + 3.0 * k[0] * t2 + 5.0 * k[1] * t4 + 7.0 * k[2] * t6 + 9.0 * k[3] * t8;
  return th * (1.0 + k[0] * t2 + k[1] * t4 + k[2] * t6 + k[3] * t8);
}
}  // namespace

Eigen::Vector3d EquidistantCamera::liftRay(const Eigen::Vector2d& uv) const {
  const Eigen::Vector2d xd((uv.x() - calib_.cx) / calib_.fx, (uv.y() - calib_.cy) / calib_.fy);
  const double thd = xd.norm();
  if (thd < 1e-12) return Eigen::Vector3d::UnitZ();
  // Newton on theta_d(theta) = |xd| (monotone for valid calibrations).
  double th = thd;
  for (int it = 0; it < 30; ++it) {
    double d;
    const double f = thetaD(calib_.dist, th, &d) - thd;
    const double step = f / d;
    th -= step;
    if (std::abs(step) < 1e-15) break;
  }
  const Eigen::Vector2d dir = xd / thd;
  return Eigen::Vector3d(std::sin(th) * dir.x(), std::sin(th) * dir.y(), std::cos(th));
}

bool EquidistantCamera::project(const Eigen::Vector3d& p, Eigen::Vector2d* uv,
                                Eigen::Matrix<double, 2, 3>* d_uv_d_p) const {
  const double n = p.norm();
  if (n < 1e-12) return false;
  const double r = std::hypot(p.x(), p.y());
  const double fx = calib_.fx, fy = calib_.fy;
  if (r < 1e-9 * n) {  // on the optical axis: the model is the pinhole to first order
    if (p.z() <= 0) return false;
    *uv = Eigen::Vector2d(calib_.cx, calib_.cy);
    if (d_uv_d_p) *d_uv_d_p << fx / p.z(), 0.0, 0.0, 0.0, fy / p.z(), 0.0;
    return true;
  }
  const double th = std::atan2(r, p.z());
  double dthd;
  const double thd = thetaD(calib_.dist, th, &dthd);
  const double s = thd / r;  // xd = s X, yd = s Y
  *uv = Eigen::Vector2d(fx * s * p.x() + calib_.cx, fy * s * p.y() + calib_.cy);
  if (d_uv_d_p) {
    const double rho2 = r * r + p.z() * p.z();
    const Eigen::Vector3d d_th_d_p(p.z() * p.x() / (r * rho2), p.z() * p.y() / (r * rho2), -r / rho2);
    const Eigen::Vector3d d_r_d_p(p.x() / r, p.y() / r, 0.0);
    const Eigen::Vector3d d_s_d_p = (dthd * d_th_d_p - s * d_r_d_p) / r;
    Eigen::Matrix<double, 2, 3> J;
    J.row(0) = p.x() * d_s_d_p.transpose();
    J.row(1) = p.y() * d_s_d_p.transpose();
    J(0, 0) += s;
    J(1, 1) += s;
    J.row(0) *= fx;
    J.row(1) *= fy;
    *d_uv_d_p = J;
  }
  return true;
}

std::shared_ptr<const CameraModel> makeCameraModel(const CameraCalib& calib) {
  switch (calib.model) {
    case CameraModelType::kPinholeRadtan:
      return std::make_shared<PinholeRadtanCamera>(calib);
    case CameraModelType::kEquidistant:
      return std::make_shared<EquidistantCamera>(calib);
  }
  throw std::invalid_argument("makeCameraModel: unknown camera model");
}

}  // namespace vins_core
