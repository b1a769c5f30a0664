#include "feature_tracker/klt_tracker.h"

#include <opencv2/video/tracking.hpp>

namespace feature_tracker {

Pyramid buildPyramid(const cv::Mat& image, const KltOptions& opt, bool with_derivatives) {
  Pyramid pyr;
  buildPyramid(image, opt, with_derivatives, &pyr);
  return pyr;
}

void buildPyramid(const cv::Mat& image, const KltOptions& opt, bool with_derivatives, Pyramid* pyr) {
  // A vector whose layout (levels, derivatives) changes is rebuilt from scratch; otherwise OpenCV reuses each Mat.
  const size_t n = static_cast<size_t>(opt.levels + 1) * (with_derivatives ? 2 : 1);
  if (pyr->size() != n) pyr->clear();
  cv::buildOpticalFlowPyramid(image, *pyr, cv::Size(opt.window, opt.window), opt.levels, with_derivatives);
}

std::vector<KltResult> trackKlt(const Pyramid& a, const Pyramid& b, const std::vector<cv::Point2f>& from,
                                const std::vector<cv::Point2f>& guess, std::vector<cv::Point2f>* to,
                                const KltOptions& opt) {
  std::vector<KltResult> res(from.size(), KltResult::kOk);
  *to = guess;
  if (from.empty()) return res;
  const cv::Size win(opt.window, opt.window);
  const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, opt.max_iterations, opt.epsilon_px);
  std::vector<uchar> st;
  std::vector<float> err;
  cv::calcOpticalFlowPyrLK(a, b, from, *to, st, err, win, opt.levels, crit, cv::OPTFLOW_USE_INITIAL_FLOW);
  const cv::Size sz = b[0].size();
  for (size_t i = 0; i < from.size(); ++i) {
    if (!st[i]) {
      res[i] = KltResult::kLost;
      continue;
    }
    const cv::Point2f& p = (*to)[i];
    if (p.x < 1 || p.y < 1 || p.x > sz.width - 2 || p.y > sz.height - 2) res[i] = KltResult::kOutside;
  }
  if (!opt.flow_back) return res;
  // Reverse check: the result tracked back must return to where it came from. The source point is the guess, within
  // flow_back_max_px for a good track, so the full image level alone (flow_back_levels = 0) is enough.
  std::vector<cv::Point2f> back = from;
  std::vector<cv::Point2f> fwd = *to;
  cv::calcOpticalFlowPyrLK(b, a, fwd, back, st, err, win, opt.flow_back_levels, crit,
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  const double max2 = opt.flow_back_max_px * opt.flow_back_max_px;
  for (size_t i = 0; i < from.size(); ++i) {
    if (res[i] != KltResult::kOk) continue;
    const cv::Point2f d = back[i] - from[i];
    if (!st[i] || d.x * d.x + d.y * d.y > max2) res[i] = KltResult::kFlowBack;
  }
  return res;
}

}  // namespace feature_tracker
