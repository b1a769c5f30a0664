// Stereo matching of the left features into the right image (paper 2.1): eq. 6 rotation-only prediction plus the
// eq. 7 disparity offset as KLT initial guess, then the epipolar distance test of eqs. 8-14.
#pragma once

#include <Eigen/Core>
#include <vector>

#include <opencv2/core.hpp>

#include "vins_core/camera_model.h"
#include "feature_tracker/klt_tracker.h"

namespace feature_tracker {

class EpipolarChecker {
 public:
  // T_c1_c0 maps left-camera points into the right camera; right_focal = f_xy of eq. 13.
  EpipolarChecker(const Eigen::Matrix4d& T_c1_c0, double right_focal);
  // Eqs. 10-13: distance in pixels of p_r from the epipolar line E p_l (both on the normalized plane, eq. 8).
  double distancePx(const Eigen::Vector3d& p_l, const Eigen::Vector3d& p_r) const;
  const Eigen::Matrix3d& essential() const { return E_; }

 private:
  Eigen::Matrix3d E_;  // eq. 9: [t]_x R
  double focal_;
};

struct StereoMatch {
  bool ok = false;
  KltResult klt = KltResult::kLost;
  bool epipolar_rejected = false;
  cv::Point2f predicted, right_uv;
  Eigen::Vector3d right_norm = Eigen::Vector3d::UnitZ();
  double epipolar_px = 0.0;
};

class StereoMatcher {
 public:
  StereoMatcher(std::shared_ptr<const vins_core::CameraModel> left, std::shared_ptr<const vins_core::CameraModel> right,
                const Eigen::Matrix4d& T_c1_c0, double offset_gain, double epipolar_max_px);

  // Eqs. 6-7 prediction for one left pixel, given the mean disparity of the last stereo pair.
  cv::Point2f predict(const cv::Point2f& left_uv, double mean_disparity) const;
  // Rotation-only part (eq. 6): where the point would be at infinite depth.
  cv::Point2f predictRotationOnly(const cv::Point2f& left_uv) const;

  // Match every left feature; `left_norm` are their eq. 8 lifts. Updates the mean disparity d_bar of eq. 7
  // from the accepted matches (|right - eq.6 prediction|).
  std::vector<StereoMatch> match(const Pyramid& left_pyr, const Pyramid& right_pyr,
                                 const std::vector<cv::Point2f>& left_uv,
                                 const std::vector<Eigen::Vector3d>& left_norm, const KltOptions& klt);

  double meanDisparity() const { return mean_disparity_; }
  const EpipolarChecker& epipolar() const { return epi_; }
  double epipolarMaxPx() const { return max_px_; }

 private:
  std::shared_ptr<const vins_core::CameraModel> left_, right_;
  Eigen::Matrix3d R_c1_c0_;
  Eigen::Vector2d offset_dir_;  // eq. 7: (t / |t|)_xy
  double gain_, max_px_;
  EpipolarChecker epi_;
  double mean_disparity_ = 0.0;  // d_bar, 0 before the first pair: eq. 6 alone
};

}  // namespace feature_tracker
