// Stereo camera and IMU calibration shared by the tracker and the estimator (loaded once per package).
// Frame convention: T_b_c maps points from camera c into the body (IMU) frame B, i.e. EuRoC's T_BS.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>

#include "vins_core/imu_types.h"
#include "vins_core/yaml_config.h"

namespace vins_core {

enum class CameraModelType { kPinholeRadtan, kEquidistant };

struct CameraCalib {
  CameraModelType model = CameraModelType::kPinholeRadtan;
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::array<double, 4> dist{{0, 0, 0, 0}};  // radtan: k1 k2 p1 p2; equidistant: k1 k2 k3 k4
  Eigen::Matrix4d T_b_c = Eigen::Matrix4d::Identity();

  Eigen::Matrix3d R_b_c() const { return T_b_c.topLeftCorner<3, 3>(); }
  Eigen::Vector3d p_b_c() const { return T_b_c.topRightCorner<3, 1>(); }
  double meanFocal() const { return 0.5 * (fx + fy); }
};

struct StereoCalib {
  CameraCalib cam0, cam1;  // left, right
  // Right-from-left transform: maps points in the left camera frame into the right camera frame.
  Eigen::Matrix4d T_c1_c0() const { return cam1.T_b_c.inverse() * cam0.T_b_c; }
};

// Read and validate one camera block (`cam0`, `cam1`): refuses unknown keys, size 0, bad intrinsics,
// non-orthonormal rotation.
CameraCalib loadCameraCalib(const YamlConfig& cfg, const std::string& section);
StereoCalib loadStereoCalib(const YamlConfig& cfg);
ImuNoise loadImuNoise(const YamlConfig& cfg);
// Top-level max_stamp_jump [s] (vins_core/stamp_jump.h), read by the tracker and the estimator alike.
double loadMaxStampJump(const YamlConfig& cfg);

// Top-level keys the shared YAML may hold (both packages' sections).
const std::set<std::string>& knownTopLevelKeys();

}  // namespace vins_core
