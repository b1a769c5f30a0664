// Pyramidal KLT with an initial guess and the forward-backward (reverse tracking) check, on pyramids built once per
// image (cv::buildOpticalFlowPyramid) and shared by temporal and stereo tracking.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace feature_tracker {

struct KltOptions {
  int window = 21;
  int levels = 3;
  bool flow_back = true;
  double flow_back_max_px = 0.5;  // forward-backward disagreement that drops a track
  int flow_back_levels = 0;       // pyramid levels above 0 for the reverse pass (it starts at the source point)
  // Per-level stopping rule. 0.03 px is well below the accuracy that matters (eq. 14 threshold 1.5 px); features
  // that do not converge stop after 20 steps instead of OpenCV's 30, which is most of the stereo KLT cost.
  int max_iterations = 20;
  double epsilon_px = 0.03;
};

using Pyramid = std::vector<cv::Mat>;

// with_derivatives: also store the Scharr derivatives of every level. Only a pyramid that serves as the source
// ("a" below) of some KLT call needs them; calcOpticalFlowPyrLK recomputes them per call otherwise.
Pyramid buildPyramid(const cv::Mat& image, const KltOptions& opt, bool with_derivatives = true);
// The same into *pyr, reusing its buffers when the sizes match (no per-frame allocation and page faults). The
// levels of *pyr are overwritten in place: nothing else may still read them.
void buildPyramid(const cv::Mat& image, const KltOptions& opt, bool with_derivatives, Pyramid* pyr);

enum class KltResult : unsigned char { kOk, kLost, kFlowBack, kOutside };

// Tracks `from` (pyramid a) into pyramid b starting at `guess` (OPTFLOW_USE_INITIAL_FLOW); `to` receives the
// result. With flow_back, the result is tracked back into a and must land within flow_back_max_px of `from`.
std::vector<KltResult> trackKlt(const Pyramid& a, const Pyramid& b, const std::vector<cv::Point2f>& from,
                                const std::vector<cv::Point2f>& guess, std::vector<cv::Point2f>* to,
                                const KltOptions& opt);

}  // namespace feature_tracker
