#include "feature_tracker/input_guard.h"

#include <cmath>
#include <sstream>

#include <opencv2/imgproc.hpp>

namespace feature_tracker {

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

cv::Mat toMono8(const RawImage& img, std::string* reason) {
  EncodingInfo info;
  if (!encodingInfo(img.encoding, &info)) {
    *reason = "unsupported encoding '" + img.encoding + "' (use mono8, mono16, rgb8, bgr8, rgba8 or bgra8)";
    return cv::Mat();
  }
  const size_t row_bytes = static_cast<size_t>(img.width) * CV_ELEM_SIZE(info.type);
  std::ostringstream os;
  if (img.width <= 0 || img.height <= 0) {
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
    host.convertTo(out, CV_8U, 1.0 / 256.0);
    return out;
  }
  cv::cvtColor(view, out, info.to_gray);
  return out;
}

ImuGate::Verdict ImuGate::check(int64_t t_ns, const Eigen::Vector3d& gyro) {
  if (!gyro.allFinite()) {
    ++non_finite_;
    return Verdict::kNonFinite;
  }
  if (last_ns_ >= 0 && t_ns <= last_ns_) {
    ++out_of_order_;
    return Verdict::kOutOfOrder;
  }
  const bool gap = last_ns_ >= 0 && t_ns - last_ns_ > max_gap_ns_;
  if (gap) {
    ++gaps_;
    last_gap_ns_ = t_ns - last_ns_;
  }
  last_ns_ = t_ns;
  return gap ? Verdict::kAcceptedAfterGap : Verdict::kAccepted;
}

std::string ImuGate::describe(Verdict v, const std::string& topic) const {
  std::ostringstream os;
  switch (v) {
    case Verdict::kAccepted:
      return "";
    case Verdict::kNonFinite:
      os << topic << ": non-finite angular velocity; sample skipped (" << non_finite_ << " so far)";
      break;
    case Verdict::kOutOfOrder:
      os << topic << ": sample not after the previous one (" << last_ns_ << " ns); skipped (" << out_of_order_
         << " so far)";
      break;
    case Verdict::kAcceptedAfterGap:
      os << topic << ": gap of " << 1e-6 * static_cast<double>(last_gap_ns_) << " ms before the sample at " << last_ns_
         << " ns (limit " << 1e-6 * static_cast<double>(max_gap_ns_)
         << " ms); frames across it are tracked without prediction (" << gaps_ << " gaps so far)";
      break;
  }
  return os.str();
}

std::string ImuWatch::onFrame(int64_t stamp_ns, bool prediction_used, int64_t last_imu_ns,
                              const std::string& imu_topic) {
  if (prediction_used) {
    run_ = 0;
    return "";
  }
  ++without_;
  const bool imu_missing = last_imu_ns < 0 || stamp_ns - last_imu_ns > max_age_ns_;
  run_ = imu_missing ? run_ + 1 : 0;
  if (warned_ || run_ < frames_) return "";
  warned_ = true;
  std::ostringstream os;
  os << imu_topic << ": "
     << (last_imu_ns < 0 ? std::string("no IMU sample received")
                         : "no IMU sample for " + std::to_string((stamp_ns - last_imu_ns) / 1'000'000) + " ms")
     << " after " << frames_ << " stereo pairs; tracking without the eq. 1-5 prediction (warned once)";
  return os.str();
}

std::string RefusalLog::refuse(const std::string& stream, const std::string& reason) {
  ++count_;
  if (per_stream_[stream]++ > 0) return "";
  // Reasons from StereoTracker::checkImage already start with the stream name.
  const std::string prefix = stream + ": ";
  const std::string why = reason.compare(0, prefix.size(), prefix) == 0 ? reason.substr(prefix.size()) : reason;
  return prefix + "frame skipped: " + why + " (logged once for this stream; all such frames are counted)";
}

}  // namespace feature_tracker
