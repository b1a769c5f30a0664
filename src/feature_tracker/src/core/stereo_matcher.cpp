#include "feature_tracker/stereo_matcher.h"

#include <cmath>

namespace feature_tracker {

namespace {
Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}
}  // namespace

EpipolarChecker::EpipolarChecker(const Eigen::Matrix4d& T_c1_c0, double right_focal) : focal_(right_focal) {
  E_ = skew(T_c1_c0.topRightCorner<3, 1>()) * T_c1_c0.topLeftCorner<3, 3>();  // eq. 9
}

double EpipolarChecker::distancePx(const Eigen::Vector3d& p_l, const Eigen::Vector3d& p_r) const {
  const Eigen::Vector3d l = E_ * (p_l / p_l.z());                  // eq. 10
  const double n = std::hypot(l.x(), l.y());
  if (n < 1e-12) return 0.0;
  const double d = (p_r / p_r.z()).dot(l / n);                     // eqs. 11-12
  return std::abs(d) * focal_;                                     // eq. 13
}

StereoMatcher::StereoMatcher(std::shared_ptr<const vins_core::CameraModel> left, std::shared_ptr<const vins_core::CameraModel> right,
                             const Eigen::Matrix4d& T_c1_c0, double offset_gain, double epipolar_max_px)
    : left_(std::move(left)),
      right_(std::move(right)),
      R_c1_c0_(T_c1_c0.topLeftCorner<3, 3>()),
      gain_(offset_gain),
      max_px_(epipolar_max_px),
      epi_(T_c1_c0, right_->calib().meanFocal()) {
  const Eigen::Vector3d t = T_c1_c0.topRightCorner<3, 1>();
  offset_dir_ = (t / t.norm()).head<2>();
}

cv::Point2f StereoMatcher::predictRotationOnly(const cv::Point2f& l) const {
  const Eigen::Vector3d ray = left_->liftRay(Eigen::Vector2d(l.x, l.y));
  Eigen::Vector2d uv;
  if (!right_->project(R_c1_c0_ * ray, &uv) || !uv.allFinite()) return l;  // eq. 6
  return cv::Point2f(static_cast<float>(uv.x()), static_cast<float>(uv.y()));
}

cv::Point2f StereoMatcher::predict(const cv::Point2f& l, double d_bar) const {
  const cv::Point2f p = predictRotationOnly(l);
  const Eigen::Vector2d off = gain_ * d_bar * offset_dir_;  // eq. 7
  return p + cv::Point2f(static_cast<float>(off.x()), static_cast<float>(off.y()));
}

std::vector<StereoMatch> StereoMatcher::match(const Pyramid& left_pyr, const Pyramid& right_pyr,
                                              const std::vector<cv::Point2f>& left_uv,
                                              const std::vector<Eigen::Vector3d>& left_norm,
                                              const KltOptions& klt) {
  const size_t n = left_uv.size();
  std::vector<StereoMatch> out(n);
  std::vector<cv::Point2f> rot_only(n), guess(n), right;
  const Eigen::Vector2d off = gain_ * mean_disparity_ * offset_dir_;  // eq. 7
  const cv::Point2f off_cv(static_cast<float>(off.x()), static_cast<float>(off.y()));
  for (size_t i = 0; i < n; ++i) {
    rot_only[i] = predictRotationOnly(left_uv[i]);  // eq. 6
    guess[i] = rot_only[i] + off_cv;
    out[i].predicted = guess[i];
  }
  const std::vector<KltResult> st = trackKlt(left_pyr, right_pyr, left_uv, guess, &right, klt);
  double disp_sum = 0.0;
  int disp_n = 0;
  for (size_t i = 0; i < n; ++i) {
    StereoMatch& m = out[i];
    m.klt = st[i];
    if (st[i] != KltResult::kOk) continue;
    m.right_uv = right[i];
    const Eigen::Vector3d ray = right_->liftRay(Eigen::Vector2d(right[i].x, right[i].y));
    if (ray.z() < 1e-6) continue;
    m.right_norm = ray / ray.z();                                  // eq. 8
    m.epipolar_px = epi_.distancePx(left_norm[i], m.right_norm);
    if (!(m.epipolar_px < max_px_)) {                              // eq. 14
      m.epipolar_rejected = true;
      continue;
    }
    m.ok = true;
    const cv::Point2f d = right[i] - rot_only[i];
    disp_sum += std::hypot(d.x, d.y);
    ++disp_n;
  }
  if (disp_n > 0) mean_disparity_ = disp_sum / disp_n;  // d_bar of eq. 7 for the next pair
  return out;
}

}  // namespace feature_tracker
