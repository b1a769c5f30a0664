// Camera projection models of the front end: pinhole with radial-tangential distortion (EuRoC) and equidistant
// fisheye (Kannala-Brandt, TUM-VI / T265 style). pi() of eq. 5 is project(), pi^-1() of eqs. 5, 6, 8 is lift().
#pragma once

#include <Eigen/Core>
#include <memory>

#include "vins_core/calibration.h"

namespace vins_core {

class CameraModel {
 public:
  explicit CameraModel(const CameraCalib& calib) : calib_(calib) {}
  virtual ~CameraModel() = default;

  // Pixel (distorted) -> unit bearing vector in the camera frame (iterative undistortion).
  virtual Eigen::Vector3d liftRay(const Eigen::Vector2d& uv) const = 0;
  // 3D point in the camera frame -> pixel; d_uv_d_p (optional) is the 2x3 Jacobian w.r.t. the point.
  // Returns false when the point cannot be projected (behind the camera or outside the model's domain).
  virtual bool project(const Eigen::Vector3d& p, Eigen::Vector2d* uv,
                       Eigen::Matrix<double, 2, 3>* d_uv_d_p = nullptr) const = 0;

  // Pixel -> normalized plane (x, y, 1) (eq. 8); false for rays at or behind 90 degrees (wide fisheye).
  bool liftNormalized(const Eigen::Vector2d& uv, Eigen::Vector3d* xy1) const;
  // Normalized plane (x, y) -> pixel with the 2x2 Jacobian w.r.t. (x, y).
  Eigen::Vector2d projectNormalized(const Eigen::Vector2d& xy, Eigen::Matrix2d* d_uv_d_xy = nullptr) const;
  // Undistorted pixel K * (x, y, 1): the coordinates fundamental-matrix RANSAC works on.
  Eigen::Vector2d undistortedPixel(const Eigen::Vector3d& xy1) const {
    return {calib_.fx * xy1.x() / xy1.z() + calib_.cx, calib_.fy * xy1.y() / xy1.z() + calib_.cy};
  }

  const CameraCalib& calib() const { return calib_; }
  int width() const { return calib_.width; }
  int height() const { return calib_.height; }
  bool inImage(const Eigen::Vector2d& uv, double border = 0.0) const {
    return uv.x() >= border && uv.y() >= border && uv.x() <= calib_.width - 1 - border &&
           uv.y() <= calib_.height - 1 - border;
  }

 protected:
  CameraCalib calib_;
};

class PinholeRadtanCamera : public CameraModel {
 public:
  using CameraModel::CameraModel;
  Eigen::Vector3d liftRay(const Eigen::Vector2d& uv) const override;
  bool project(const Eigen::Vector3d& p, Eigen::Vector2d* uv,
               Eigen::Matrix<double, 2, 3>* d_uv_d_p = nullptr) const override;
  // Radial-tangential distortion on the normalized plane with its 2x2 Jacobian.
  Eigen::Vector2d distort(const Eigen::Vector2d& xy, Eigen::Matrix2d* d_dist_d_xy = nullptr) const;
};

class EquidistantCamera : public CameraModel {
 public:
  using CameraModel::CameraModel;
  Eigen::Vector3d liftRay(const Eigen::Vector2d& uv) const override;
  bool project(const Eigen::Vector3d& p, Eigen::Vector2d* uv,
               Eigen::Matrix<double, 2, 3>* d_uv_d_p = nullptr) const override;
};

// Factory: the model named by the calibration.
std::shared_ptr<const CameraModel> makeCameraModel(const CameraCalib& calib);

}  // namespace vins_core
