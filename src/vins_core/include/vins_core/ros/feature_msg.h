// Wire format of FeatureFrame (feature_frame.h) as sensor_msgs/PointCloud, the ONE place the channel layout is
// written (docs/architecture.md, DESIGN.md "The feature message"). Header-only so that both packages use it.
//   points[i] = left normalized point (x, y, 1); header.stamp = left image stamp; frame_id "cam0";
//   channels, in this order: id, u, v, velocity_x, velocity_y, has_right, right_x, right_y, right_u, right_v,
//   track_count.
#pragma once

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include <sensor_msgs/PointCloud.h>

#include "vins_core/feature_frame.h"

namespace vins_core {

// Thrown by decode() for a message that does not follow the layout; what() names the channel.
class FeatureMsgError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace feature_msg {
enum Channel : int { kId = 0, kU, kV, kVelX, kVelY, kHasRight, kRightX, kRightY, kRightU, kRightV, kTrackCount,
                     kNumChannels };
inline const char* channelName(int c) {
  static const char* kNames[kNumChannels] = {"id",          "u",       "v",       "velocity_x",
                                             "velocity_y",  "has_right", "right_x", "right_y",
                                             "right_u",     "right_v", "track_count"};
  return kNames[c];
}
inline const char* frameId() { return "cam0"; }
}  // namespace feature_msg

inline sensor_msgs::PointCloud encode(const FeatureFrame& frame) {
  using namespace feature_msg;
  sensor_msgs::PointCloud msg;
  msg.header.stamp.fromNSec(static_cast<uint64_t>(frame.stamp_ns));
  msg.header.frame_id = frameId();
  const size_t n = frame.features.size();
  msg.points.resize(n);
  msg.channels.resize(kNumChannels);
  for (int c = 0; c < kNumChannels; ++c) {
    msg.channels[c].name = channelName(c);
    msg.channels[c].values.resize(n);
  }
  for (size_t i = 0; i < n; ++i) {
    const FeaturePoint& f = frame.features[i];
    msg.points[i].x = static_cast<float>(f.left_norm.x());
    msg.points[i].y = static_cast<float>(f.left_norm.y());
    msg.points[i].z = 1.0f;
    // Channels are float32: ids and counts stay exact below 2^24 (16.7 M tracks).
    msg.channels[kId].values[i] = static_cast<float>(f.id);
    msg.channels[kU].values[i] = static_cast<float>(f.left_uv.x());
    msg.channels[kV].values[i] = static_cast<float>(f.left_uv.y());
    msg.channels[kVelX].values[i] = static_cast<float>(f.left_velocity.x());
    msg.channels[kVelY].values[i] = static_cast<float>(f.left_velocity.y());
    msg.channels[kHasRight].values[i] = f.has_right ? 1.0f : 0.0f;
    msg.channels[kRightX].values[i] = f.has_right ? static_cast<float>(f.right_norm.x()) : 0.0f;
    msg.channels[kRightY].values[i] = f.has_right ? static_cast<float>(f.right_norm.y()) : 0.0f;
    msg.channels[kRightU].values[i] = f.has_right ? static_cast<float>(f.right_uv.x()) : 0.0f;
    msg.channels[kRightV].values[i] = f.has_right ? static_cast<float>(f.right_uv.y()) : 0.0f;
    msg.channels[kTrackCount].values[i] = static_cast<float>(f.track_count);
  }
  return msg;
}

// Throws FeatureMsgError when a channel is missing, misnamed, of the wrong length, or a value is not finite.
inline FeatureFrame decode(const sensor_msgs::PointCloud& msg) {
  using namespace feature_msg;
  if (msg.channels.size() != static_cast<size_t>(kNumChannels))
    throw FeatureMsgError("feature message: expected " + std::to_string(kNumChannels) + " channels, got " +
                          std::to_string(msg.channels.size()));
  const size_t n = msg.points.size();
  for (int c = 0; c < kNumChannels; ++c) {
    if (msg.channels[c].name != channelName(c))
      throw FeatureMsgError("feature message: channel " + std::to_string(c) + " is '" + msg.channels[c].name +
                            "', expected '" + channelName(c) + "'");
    if (msg.channels[c].values.size() != n)
      throw FeatureMsgError(std::string("feature message: channel '") + channelName(c) + "' has " +
                            std::to_string(msg.channels[c].values.size()) + " values for " + std::to_string(n) +
                            " points");
  }
  FeatureFrame frame;
  frame.stamp_ns = static_cast<int64_t>(msg.header.stamp.toNSec());
  frame.features.resize(n);
  for (size_t i = 0; i < n; ++i) {
    auto ch = [&](int c) {
      const float v = msg.channels[c].values[i];
      if (!std::isfinite(v))
        throw FeatureMsgError(std::string("feature message: channel '") + channelName(c) + "' value " +
                              std::to_string(i) + " is not finite");
      return static_cast<double>(v);
    };
    const auto& p = msg.points[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y))
      throw FeatureMsgError("feature message: point " + std::to_string(i) + " is not finite");
    FeaturePoint& f = frame.features[i];
    f.id = static_cast<int>(std::lround(ch(kId)));
    f.left_norm = Eigen::Vector3d(p.x, p.y, 1.0);
    f.left_uv = Eigen::Vector2d(ch(kU), ch(kV));
    f.left_velocity = Eigen::Vector2d(ch(kVelX), ch(kVelY));
    f.has_right = ch(kHasRight) > 0.5;
    if (f.has_right) {
      f.right_norm = Eigen::Vector3d(ch(kRightX), ch(kRightY), 1.0);
      f.right_uv = Eigen::Vector2d(ch(kRightU), ch(kRightV));
    }
    f.track_count = static_cast<int>(std::lround(ch(kTrackCount)));
  }
  return frame;
}

}  // namespace vins_core
