#include "feature_tracker/detector.h"

#include <opencv2/imgproc.hpp>

namespace feature_tracker {

std::vector<cv::Point2f> detectNewFeatures(const cv::Mat& image, const std::vector<cv::Point2f>& existing,
                                           const DetectorOptions& opt, const cv::Mat& allowed) {
  std::vector<cv::Point2f> corners;
  const int wanted = opt.max_cnt - static_cast<int>(existing.size());
  if (wanted <= 0) return corners;
  cv::Mat mask = allowed.empty() ? cv::Mat(image.size(), CV_8UC1, cv::Scalar(255)) : allowed.clone();
  for (const auto& p : existing) cv::circle(mask, p, opt.min_dist, cv::Scalar(0), cv::FILLED);
  cv::goodFeaturesToTrack(image, corners, wanted, opt.quality_level, opt.min_dist, mask);
  return corners;
}

StereoCoverage::StereoCoverage(cv::Size image, int cell_px)
    : size_(image),
      cell_(cell_px),
      tries_(cv::Mat::zeros((image.height + cell_px - 1) / cell_px, (image.width + cell_px - 1) / cell_px, CV_32F)),
      hits_(tries_.clone()) {}

void StereoCoverage::update(const cv::Point2f& p, bool matched) {
  const int cx = static_cast<int>(p.x) / cell_, cy = static_cast<int>(p.y) / cell_;
  if (cx < 0 || cy < 0 || cx >= tries_.cols || cy >= tries_.rows) return;
  // Exponential forgetting (~50 observations) so that a cell recovers when the scene changes.
  constexpr float kDecay = 0.98f;
  tries_.at<float>(cy, cx) = kDecay * tries_.at<float>(cy, cx) + 1.f;
  hits_.at<float>(cy, cx) = kDecay * hits_.at<float>(cy, cx) + (matched ? 1.f : 0.f);
}

double StereoCoverage::rate(const cv::Point2f& p) const {
  const int cx = static_cast<int>(p.x) / cell_, cy = static_cast<int>(p.y) / cell_;
  if (cx < 0 || cy < 0 || cx >= tries_.cols || cy >= tries_.rows || tries_.at<float>(cy, cx) <= 0.f) return -1.0;
  return hits_.at<float>(cy, cx) / tries_.at<float>(cy, cx);
}

cv::Mat StereoCoverage::detectionMask(double min_rate, double min_tries) const {
  cv::Mat mask(size_, CV_8UC1, cv::Scalar(255));
  for (int r = 0; r < tries_.rows; ++r)
    for (int c = 0; c < tries_.cols; ++c) {
      const float t = tries_.at<float>(r, c);
      if (t >= min_tries && hits_.at<float>(r, c) < min_rate * t)
        cv::rectangle(mask, cv::Rect(c * cell_, r * cell_, cell_, cell_), cv::Scalar(0), cv::FILLED);
    }
  return mask;
}

}  // namespace feature_tracker
