// Image conversion to the mono8 the tracker takes, shared by the tracker's ROS shell and the dataset readers
// (bag images), without ROS: the caller fills RawImage from its sensor_msgs/Image (vins_core/ros/image_msg.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

namespace vins_core {

// An image as it comes off the wire (sensor_msgs/Image fields).
struct RawImage {
  int width = 0, height = 0;
  std::string encoding;  // sensor_msgs/image_encodings names
  bool is_bigendian = false;
  size_t step = 0;       // bytes per row
  const uint8_t* data = nullptr;
  size_t size = 0;       // bytes available at data
};

// mono8 of a raw image: mono8/8UC1 as a view of the buffer (no copy); rgb8, bgr8, rgba8, bgra8 converted to grey;
// mono16/16UC1 (either byte order) are scaled by their real bit depth: value * 255 / (2^bit_depth - 1), saturated,
// so a 12-bit camera (values up to 4095) fills 0..255 instead of keeping a dark top byte (bit_depth 16: value / 256
// as before, for full-range 16-bit data). bit_depth (8..16) is ignored for 8-bit encodings. Anything else, or a
// step/size that does not fit width x height, returns an empty Mat and the reason in *reason.
cv::Mat toMono8(const RawImage& img, std::string* reason, int bit_depth = 16);

}  // namespace vins_core
