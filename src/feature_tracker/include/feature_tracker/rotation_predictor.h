// IMU rotation prediction of the front end (paper 2.1, eqs. 1-5): integrate the gyro between two image stamps with
// the current bias, rotate the result into the left camera and predict where each previous feature appears.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <vector>

#include <opencv2/core.hpp>

#include "vins_core/camera_model.h"

namespace feature_tracker {

class RotationPredictor {
 public:
  // R_b_c: rotation of the left camera in the body (IMU) frame ({}^B_{C_l}R of eq. 4).
  explicit RotationPredictor(const Eigen::Matrix3d& R_b_c) : R_b_c_(R_b_c) {}

  // Samples must arrive in time order; out-of-order or duplicate samples are dropped and counted. A sample more than
  // kStampBackToleranceS before the last one (clock jump back) restarts the buffer instead.
  void addGyro(int64_t t_ns, const Eigen::Vector3d& gyro);
  void setGyroBias(const Eigen::Vector3d& b_g) { b_g_ = b_g; }
  const Eigen::Vector3d& gyroBias() const { return b_g_; }

  // Eqs. 1-3: {}^{B_k}_{B_{k+1}}R between t0 and t1 as the product over the IMU steps of the exact exponential of
  // each bias-corrected step (the limit of eq. 2's first-order factor; stays orthonormal). Returns false when
  // the buffer does not cover [t0, t1] or has a gap over max_gap_ns (then R is identity).
  bool integrate(int64_t t0_ns, int64_t t1_ns, Eigen::Matrix3d* R_bk_bk1) const;

  // Eq. 4: {}^{C_{k+1}}_{C_k}R = R_b_c^T  R_bk_bk1^T  R_b_c (maps rays of C_k into C_{k+1}).
  Eigen::Matrix3d cameraRotation(const Eigen::Matrix3d& R_bk_bk1) const {
    return R_b_c_.transpose() * R_bk_bk1.transpose() * R_b_c_;
  }

  // Eq. 5 for every point: pi(R_ck1_ck pi^-1(u)). Points that cannot be predicted keep their old position.
  static std::vector<cv::Point2f> predict(const vins_core::CameraModel& cam, const Eigen::Matrix3d& R_ck1_ck,
                                          const std::vector<cv::Point2f>& pts);

  // Drop samples older than t_ns (keeps the last one before it for interpolation).
  void discardBefore(int64_t t_ns);
  void clear() { buf_.clear(); }  // a camera clock jump: the buffered samples belong to the old timeline

  int droppedSamples() const { return dropped_; }
  size_t bufferSize() const { return buf_.size(); }
  int64_t max_gap_ns = 50'000'000;  // a larger hole between samples invalidates the prediction

 private:
  struct Sample {
    int64_t t_ns;
    Eigen::Vector3d w;
  };
  Eigen::Matrix3d R_b_c_;
  Eigen::Vector3d b_g_ = Eigen::Vector3d::Zero();
  std::deque<Sample> buf_;
  int dropped_ = 0;
};

}  // namespace feature_tracker
