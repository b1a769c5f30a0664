// Small helpers of the tracker's steps (tracker_*.cpp): point conversion and the two medians.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace feature_tracker {

inline cv::Point2f toCv(const Eigen::Vector2d& v) {
  return cv::Point2f(static_cast<float>(v.x()), static_cast<float>(v.y()));
}

// Median intensity from the histogram of every second pixel of every second row (robust to a bright occluder in
// one view, unlike the mean).
inline int medianIntensity(const cv::Mat& img) {
  int hist[256] = {0};
  size_t n = 0;
  for (int r = 0; r < img.rows; r += 2) {
    const uchar* p = img.ptr<uchar>(r);
    for (int c = 0; c < img.cols; c += 2, ++n) ++hist[p[c]];
  }
  const size_t half = n / 2;
  size_t acc = 0;
  for (int i = 0; i < 256; ++i)
    if ((acc += hist[i]) >= half) return i;
  return 255;
}

// The upper median (element n / 2 in order); 0 for none.
inline double upperMedian(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace feature_tracker
