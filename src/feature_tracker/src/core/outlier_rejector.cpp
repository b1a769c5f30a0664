#include "feature_tracker/outlier_rejector.h"

#include <cmath>

#include <opencv2/calib3d.hpp>

namespace feature_tracker {

namespace {
// Larger of the two point-to-epipolar-line distances [px] for x_b^T F x_a = 0.
double epipolarDistance(const cv::Matx33d& F, const cv::Point2f& pa, const cv::Point2f& pb) {
  const cv::Vec3d a(pa.x, pa.y, 1.0), b(pb.x, pb.y, 1.0);
  const cv::Vec3d lb = F * a, la = F.t() * b;
  const double e = b.dot(lb);
  const double db = std::abs(e) / std::max(1e-12, std::hypot(lb[0], lb[1]));
  const double da = std::abs(e) / std::max(1e-12, std::hypot(la[0], la[1]));
  return std::max(da, db);
}
}  // namespace

std::vector<bool> fundamentalInliers(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b,
                                     double threshold_px, double confidence) {
  std::vector<bool> keep(a.size(), true);
  if (a.size() < 8 || a.size() != b.size()) return keep;
  std::vector<uchar> mask;
  const cv::Mat F = cv::findFundamentalMat(a, b, cv::FM_RANSAC, threshold_px, confidence, 2000, mask);
  if (F.empty() || F.rows != 3 || mask.size() != a.size()) return keep;  // degenerate set: no verdict
  // The RANSAC model comes from a minimal sample; re-fit it on all its inliers (8-point, least squares) and
  // classify again, so that noisy but correct matches near the threshold are not lost.
  std::vector<cv::Point2f> ia, ib;
  for (size_t i = 0; i < a.size(); ++i)
    if (mask[i]) {
      ia.push_back(a[i]);
      ib.push_back(b[i]);
    }
  cv::Matx33d Fm(F.ptr<double>());
  if (ia.size() >= 8) {
    const cv::Mat F8 = cv::findFundamentalMat(ia, ib, cv::FM_8POINT);
    if (F8.rows == 3 && F8.cols == 3) Fm = cv::Matx33d(F8.ptr<double>());
  }
  for (size_t i = 0; i < a.size(); ++i) keep[i] = epipolarDistance(Fm, a[i], b[i]) <= threshold_px;
  return keep;
}

}  // namespace feature_tracker
