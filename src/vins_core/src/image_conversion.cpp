#include "vins_core/image_conversion.h"

#include <sstream>

#include <opencv2/imgproc.hpp>

namespace vins_core {

namespace {
struct EncodingInfo {
  int type;      // CV type of one pixel
  int to_gray;   // cv::cvtColor code, -1 for none
  bool sixteen;  // 16-bit grey
};
bool encodingInfo(const std::string& e, EncodingInfo* info) {
  if (e == "mono8" || e == "8UC1") *info = {CV_8UC1, -1, false};
  else if (e == "rgb8") *info = {CV_8UC3, cv::COLOR_RGB2GRAY, false};
  else if (e == "bgr8" || e == "8UC3") *info = {CV_8UC3, cv::COLOR_BGR2GRAY, false};
  else if (e == "rgba8") *info = {CV_8UC4, cv::COLOR_RGBA2GRAY, false};
  else if (e == "bgra8" || e == "8UC4") *info = {CV_8UC4, cv::COLOR_BGRA2GRAY, false};
  else if (e == "mono16" || e == "16UC1") *info = {CV_16UC1, -1, true};
  else return false;
  return true;
}
bool hostIsBigEndian() {
  const uint16_t one = 1;
  return *reinterpret_cast<const uint8_t*>(&one) == 0;
}
}  // namespace

cv::Mat toMono8(const RawImage& img, std::string* reason, int bit_depth) {
  EncodingInfo info;
  if (!encodingInfo(img.encoding, &info)) {
    *reason = "unsupported encoding '" + img.encoding + "' (use mono8, mono16, rgb8, bgr8, rgba8 or bgra8)";
    return cv::Mat();
  }
  const size_t row_bytes = static_cast<size_t>(img.width) * CV_ELEM_SIZE(info.type);
  std::ostringstream os;
  if (info.sixteen && (bit_depth < 8 || bit_depth > 16)) {
    os << "bit depth " << bit_depth << " of a 16-bit image must be 8..16";
  } else if (img.width <= 0 || img.height <= 0) {
    os << "empty image (" << img.width << "x" << img.height << ")";
  } else if (img.step < row_bytes) {
    os << "step " << img.step << " bytes is less than width x pixel size = " << row_bytes << " (" << img.encoding
       << ")";
  } else if (img.data == nullptr || img.size < img.step * static_cast<size_t>(img.height)) {
    os << "data holds " << img.size << " bytes, " << img.step * static_cast<size_t>(img.height)
       << " needed for " << img.height << " rows of " << img.step << " bytes";
  }
  if (!os.str().empty()) {
    *reason = os.str();
    return cv::Mat();
  }
  // A view of the caller's buffer; every branch below that changes pixels writes a new one.
  const cv::Mat view(img.height, img.width, info.type, const_cast<uint8_t*>(img.data), img.step);
  if (info.type == CV_8UC1) return view;
  cv::Mat out;
  if (info.sixteen) {
    cv::Mat host = view;
    if (img.is_bigendian != hostIsBigEndian()) {
      host = cv::Mat(view.size(), CV_16UC1);
      for (int r = 0; r < view.rows; ++r) {
        const uint16_t* s = view.ptr<uint16_t>(r);
        uint16_t* d = host.ptr<uint16_t>(r);
        for (int c = 0; c < view.cols; ++c) d[c] = static_cast<uint16_t>((s[c] >> 8) | (s[c] << 8));
      }
    }
    // 16 bits: the old top-byte rule (value / 256) so full-range data convert as before; fewer: the full scale
    // 2^b - 1 maps to 255 (convertTo rounds and saturates values above the declared depth).
    const double scale = bit_depth == 16 ? 1.0 / 256.0 : 255.0 / static_cast<double>((1 << bit_depth) - 1);
    host.convertTo(out, CV_8U, scale);
    return out;
  }
  cv::cvtColor(view, out, info.to_gray);
  return out;
}

}  // namespace vins_core
