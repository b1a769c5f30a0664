// Fundamental-matrix RANSAC (paper 2.1, last step) on undistorted pixel coordinates K (x, y, 1), between the last
// two left frames, the last two right frames and the stereo pair.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace feature_tracker {

// Returns one inlier flag per correspondence. With fewer than 8 pairs nothing can be tested and all are kept.
// threshold_px: cv::findFundamentalMat's maximum distance to the epipolar line, in (undistorted) pixels.
std::vector<bool> fundamentalInliers(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b,
                                     double threshold_px, double confidence = 0.999);

}  // namespace feature_tracker
