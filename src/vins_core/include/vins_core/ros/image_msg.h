// sensor_msgs/Image -> mono8 through the one conversion (image_conversion.h): the tracker's ROS shell and the bag
// source read images the same way.
#pragma once

#include <string>

#include <opencv2/core.hpp>
#include <sensor_msgs/Image.h>

#include "vins_core/image_conversion.h"

namespace vins_core {

// A view of the message's buffer (valid while the message lives).
inline RawImage rawOf(const sensor_msgs::Image& m) {
  RawImage r;
  r.width = static_cast<int>(m.width);
  r.height = static_cast<int>(m.height);
  r.encoding = m.encoding;
  r.is_bigendian = m.is_bigendian != 0;
  r.step = m.step;
  r.data = m.data.data();
  r.size = m.data.size();
  return r;
}

// mono8 of the message; a mono8 result may share the message's buffer (see toMono8).
inline cv::Mat imageToMono8(const sensor_msgs::Image& m, std::string* reason, int bit_depth = 16) {
  return toMono8(rawOf(m), reason, bit_depth);
}

}  // namespace vins_core
