#include "feature_tracker/opencv_threads.h"

#include <opencv2/core/utility.hpp>

namespace feature_tracker {

void setOpenCvThreads(int n) { cv::setNumThreads(n <= 1 ? 0 : n); }  // OpenCV: 0 = no threading optimizations

}  // namespace feature_tracker
