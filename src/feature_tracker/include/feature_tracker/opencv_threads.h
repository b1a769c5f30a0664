// OpenCV's worker threads for the tracker's image operations (feature_tracker.opencv_threads), set by the shells
// (tracker node or nodelet, vins_offline) once per process: cv::setNumThreads is process-wide.
#pragma once

namespace feature_tracker {

// n = 1: OpenCV runs its parallel loops on the calling thread. On the 2-core target the default pool's idle
// workers spin between the tracker's short loops: the offline runner took 17 % more CPU for no shorter run.
void setOpenCvThreads(int n);

}  // namespace feature_tracker
