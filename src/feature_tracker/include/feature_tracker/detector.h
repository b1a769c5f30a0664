// Shi-Tomasi detection on the left image with a circular min_dist mask around existing tracks (paper 2.1), so that
// new corners fill the empty regions.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace feature_tracker {

struct DetectorOptions {
  int max_cnt = 200;          // total features wanted (existing + new)
  int min_dist = 25;          // [px], mask radius and the corners' minimum spacing
  double quality_level = 0.01;
  // Pyramid level of the image given to detectNewFeatures (each level halves the size). Shi-Tomasi on level 1 costs
  // a quarter of full resolution; `existing`, `allowed`, min_dist and the corners stay in full-resolution pixels.
  int level = 0;
};

// Learned stereo co-visibility of the left image: per grid cell, the decayed rate of successful stereo matches.
// Cells that keep failing (the right camera does not see them: image border, a part of the vehicle in view) are
// masked out of detection so that the max_cnt budget goes to features the back end can use as stereo features.
class StereoCoverage {
 public:
  StereoCoverage(cv::Size image, int cell_px = 24);
  void update(const cv::Point2f& left_uv, bool matched);
  // 255 where detection is allowed, 0 in cells with >= min_tries decayed attempts and a success rate below min_rate.
  cv::Mat detectionMask(double min_rate = 0.25, double min_tries = 3.0) const;
  double rate(const cv::Point2f& left_uv) const;  // -1 when the cell has no data

 private:
  cv::Size size_;
  int cell_;
  cv::Mat tries_, hits_;  // CV_32F, one element per cell
};

// Returns at most max_cnt - existing.size() new corners, none within min_dist of an existing point. `image` is the
// left image at pyramid level opt.level; `allowed` (optional) is full-resolution. With opt.level > 0 and `full_res`
// (the level-0 image) given, each corner is refined there with cv::cornerSubPix, so it sits on the corner again.
std::vector<cv::Point2f> detectNewFeatures(const cv::Mat& image, const std::vector<cv::Point2f>& existing,
                                           const DetectorOptions& opt, const cv::Mat& allowed = cv::Mat(),
                                           const cv::Mat& full_res = cv::Mat());

}  // namespace feature_tracker
