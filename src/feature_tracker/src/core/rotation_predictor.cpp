#include "feature_tracker/rotation_predictor.h"

#include "vins_core/stamp_jump.h"

#include <cmath>

namespace feature_tracker {

namespace {
Eigen::Matrix3d expSO3(const Eigen::Vector3d& phi) {
  const double a = phi.norm();
  if (a < 1e-12) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(a, phi / a).toRotationMatrix();
}
}  // namespace

void RotationPredictor::addGyro(int64_t t_ns, const Eigen::Vector3d& gyro) {
  // The IMU clock went back (a restarted bag, vins_core/stamp_jump.h): the old samples are of another timeline.
  if (gyro.allFinite() && !buf_.empty() && vins_core::classifyStampJump(buf_.back().t_ns, t_ns, 1e9) ==
                                               vins_core::StampJump::kBack)
    buf_.clear();
  if (!gyro.allFinite() || (!buf_.empty() && t_ns <= buf_.back().t_ns)) {
    ++dropped_;
    return;
  }
  buf_.push_back({t_ns, gyro});
}

bool RotationPredictor::integrate(int64_t t0, int64_t t1, Eigen::Matrix3d* R) const {
  *R = Eigen::Matrix3d::Identity();
  if (t1 <= t0) return t1 == t0;
  // Need a sample at or before t0 and one at or after t1 (or the last sample within max_gap of t1).
  if (buf_.empty() || buf_.front().t_ns > t0 || buf_.back().t_ns + max_gap_ns < t1) return false;
  // Eq. 2 takes the rate as constant over each step; the rate of a step is the linear interpolation of the two
  // samples around it at the step's midpoint (second-order accurate, unlike holding the first sample).
  Eigen::Matrix3d acc = Eigen::Matrix3d::Identity();
  for (size_t i = 0; i < buf_.size(); ++i) {
    const int64_t a = buf_[i].t_ns;
    const bool has_next = i + 1 < buf_.size();
    const int64_t b = has_next ? buf_[i + 1].t_ns : std::max(t1, a);
    if (b <= t0) continue;
    if (a >= t1) break;
    if (b - a > max_gap_ns) return false;
    const int64_t s0 = std::max(a, t0), s1 = std::min(b, t1);
    Eigen::Vector3d w = buf_[i].w;
    if (has_next) {
      const double f = (0.5 * static_cast<double>(s0 + s1) - static_cast<double>(a)) / static_cast<double>(b - a);
      w = (1.0 - f) * buf_[i].w + f * buf_[i + 1].w;
    }
    acc = acc * expSO3((w - b_g_) * (1e-9 * static_cast<double>(s1 - s0)));  // eq. 3: product over the steps
  }
  *R = acc;
  return true;
}

std::vector<cv::Point2f> RotationPredictor::predict(const vins_core::CameraModel& cam, const Eigen::Matrix3d& R_ck1_ck,
                                                    const std::vector<cv::Point2f>& pts) {
  std::vector<cv::Point2f> out(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d ray = cam.liftRay(Eigen::Vector2d(pts[i].x, pts[i].y));  // pi^-1
    Eigen::Vector2d uv;
    if (cam.project(R_ck1_ck * ray, &uv) && uv.allFinite())  // pi(R ...), eq. 5
      out[i] = cv::Point2f(static_cast<float>(uv.x()), static_cast<float>(uv.y()));
    else
      out[i] = pts[i];
  }
  return out;
}

void RotationPredictor::discardBefore(int64_t t_ns) {
  while (buf_.size() >= 2 && buf_[1].t_ns <= t_ns) buf_.pop_front();
}

}  // namespace feature_tracker
