#include "feature_tracker/detector.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace feature_tracker {

std::vector<cv::Point2f> detectNewFeatures(const cv::Mat& image, const std::vector<cv::Point2f>& existing,
                                           const DetectorOptions& opt, const cv::Mat& allowed,
                                           const cv::Mat& full_res) {
  std::vector<cv::Point2f> corners;
  const int wanted = opt.max_cnt - static_cast<int>(existing.size());
  if (wanted <= 0) return corners;
  // Level l pixel x is level 0 pixel x * 2^l (the convention of calcOpticalFlowPyrLK).
  const float scale = static_cast<float>(1 << std::max(0, opt.level));
  cv::Mat mask;
  if (allowed.empty())
    mask = cv::Mat(image.size(), CV_8UC1, cv::Scalar(255));
  else if (allowed.size() == image.size())
    mask = allowed.clone();
  else
    cv::resize(allowed, mask, image.size(), 0, 0, cv::INTER_NEAREST);
  const int min_dist = std::max(1, static_cast<int>(std::lround(opt.min_dist / scale)));
  for (const auto& p : existing) cv::circle(mask, p / scale, min_dist, cv::Scalar(0), cv::FILLED);
  // The quality threshold is relative to the strongest corner inside the mask, so Shi-Tomasi on the bounding box
  // of the free pixels (plus a margin covering the 3x3 Sobel, the 3x3 block and the 3x3 non-maximum dilation)
  // returns the same corners as on the whole image, for less work once tracks cover most of it.
  constexpr int kMargin = 4;
  cv::Rect box = cv::boundingRect(mask);
  if (box.area() == 0) return corners;
  box = cv::Rect(box.x - kMargin, box.y - kMargin, box.width + 2 * kMargin, box.height + 2 * kMargin) &
        cv::Rect(0, 0, image.cols, image.rows);
  cv::goodFeaturesToTrack(image(box), corners, wanted, opt.quality_level, min_dist, mask(box));
  const cv::Point2f off(static_cast<float>(box.x), static_cast<float>(box.y));
  for (cv::Point2f& p : corners) p = (p + off) * scale;
  if (opt.level > 0 && !full_res.empty() && !corners.empty()) {
    // A level-l corner is only known to 2^l px; a few Gauss-Newton steps on the full image put it back on the corner.
    const int half = 1 << opt.level;
    cv::cornerSubPix(full_res, corners, cv::Size(half + 1, half + 1), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 10, 0.05));
  }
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
