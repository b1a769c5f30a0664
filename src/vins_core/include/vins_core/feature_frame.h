// The front end -> back end data contract (DESIGN.md "The feature message"): one stereo frame of tracked
// features. Plain struct, keyed by int64 nanoseconds; sensor_msgs/PointCloud is only its wire format
// (feature_tracker/feature_msg.h).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace vins_core {

struct FeaturePoint {
  int id = -1;                                         // stable track id
  Eigen::Vector3d left_norm = Eigen::Vector3d::UnitZ();  // left normalized point (x, y, 1), eq. 8
  Eigen::Vector2d left_uv = Eigen::Vector2d::Zero();     // left pixel (distorted, as measured)
  Eigen::Vector2d left_velocity = Eigen::Vector2d::Zero();  // normalized-plane velocity [1/s]
  bool has_right = false;
  Eigen::Vector3d right_norm = Eigen::Vector3d::UnitZ();  // right normalized point (x, y, 1), eq. 8
  Eigen::Vector2d right_uv = Eigen::Vector2d::Zero();
  int track_count = 1;  // frames this track has been seen in the left image, this one included
};

struct FeatureFrame {
  int64_t stamp_ns = 0;  // left image stamp
  std::vector<FeaturePoint> features;
};

}  // namespace vins_core
