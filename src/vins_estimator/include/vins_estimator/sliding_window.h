// The window of N + 1 frames (eqs. 16-17): each frame's pose and speed-bias parameter blocks, its stamp and the
// preintegration from the frame before, and the two camera extrinsics. The arrays are sized once so that the
// parameter block addresses stay fixed: the Ceres problem and the marginalization prior hold them.
// Every parameter block lives in one buffer, in the order pose_0 sb_0 pose_1 sb_1 ... ext_0 ext_1 td: Ceres orders
// the blocks of an elimination group by address, so separate allocations would make the solve's summation order
// (and with it the trajectory's last bits) depend on the heap layout of the process.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "vins_core/calibration.h"
#include "vins_estimator/feature_manager.h"  // WindowPoses
#include "vins_estimator/imu_preintegration.h"
#include "vins_estimator/nav_state.h"

namespace vins_estimator {

// Pose block layout: p(3) then q(x, y, z, w), the quaternion normalized.
void setPose(double* block, const Eigen::Vector3d& p, const Eigen::Quaterniond& q);

class SlidingWindow {
 public:
  SlidingWindow(int window_size, const vins_core::StereoCalib& calib);

  int frames() const { return n_; }             // frames in the window
  int capacity() const { return capacity_; }  // N + 1
  void setFrames(int n) { n_ = n; }

  double* pose(int k) { return &blocks_[kFrameSize * k]; }                            // p_w_b, q_w_b
  double* speedBias(int k) { return &blocks_[kFrameSize * k + 7]; }                   // v_w_b, b_a, b_g
  double* extrinsic(int cam) { return &blocks_[kFrameSize * capacity_ + 7 * cam]; }  // T_b_c0, T_b_c1
  double* timeOffset() { return &blocks_[kFrameSize * capacity_ + 14]; }  // td [s]: camera stamp + td = IMU time
  const double* pose(int k) const { return &blocks_[kFrameSize * k]; }
  const double* speedBias(int k) const { return &blocks_[kFrameSize * k + 7]; }
  const double* extrinsic(int cam) const { return &blocks_[kFrameSize * capacity_ + 7 * cam]; }
  double td() const { return blocks_[kFrameSize * capacity_ + 14]; }
  int64_t stamp(int k) const { return stamp_[k]; }
  void setStamp(int k, int64_t t_ns) { stamp_[k] = t_ns; }
  // Raw gyro sample at frame k's stamp: the body rate that predicts the image motion for td (time_offset.h).
  const Eigen::Vector3d& gyro(int k) const { return gyro_[k]; }
  void setGyro(int k, const Eigen::Vector3d& w) { gyro_[k] = w; }
  // td when frame k entered the window: its stamp(k) is the camera stamp + that td (IMU clock, time_offset.h).
  double frameTd(int k) const { return frame_td_[k]; }
  void setFrameTd(int k, double td) { frame_td_[k] = td; }
  std::unique_ptr<ImuPreintegration>& pre(int k) { return pre_[k]; }  // frame k-1 -> k
  const ImuPreintegration* pre(int k) const { return pre_[k].get(); }

  NavState state(int k) const;
  Eigen::Matrix4d extrinsicMatrix(int cam) const;  // T_b_c
  WindowPoses poses(int idx) const;                // frames 0..idx and the extrinsics
  bool finite(int idx) const;                      // every state of frames 0..idx

  // Initial guess of frame idx by IMU dead reckoning from idx - 1 (eqs. 21-23 inverted); W g = [0 0 g].
  void predict(int idx, const Eigen::Vector3d& g_w);
  // Re-runs eqs. 21-23 of the intervals whose bias estimate moved past the first-order correction; returns how many.
  int repropagateIfBiasMoved(int idx);

  void clear();              // no frames; states zero, poses identity
  void dropOldest();         // frames 1..N move to 0..N-1 (a keyframe came in)
  void dropSecondNewest();   // frame N replaces N-1, its IMU merged into N-1's interval

 private:
  static constexpr int kFrameSize = 16;  // pose (7) then speed-bias (9)
  void copyFrame(int from, int to);      // pose and speed-bias blocks

  int n_ = 0;
  int capacity_ = 0;
  std::vector<double> blocks_;  // capacity_ x (pose, speed-bias), ext_0, ext_1, td (td kept across clear())
  std::vector<int64_t> stamp_;
  std::vector<Eigen::Vector3d> gyro_;
  std::vector<double> frame_td_;
  std::vector<std::unique_ptr<ImuPreintegration>> pre_;
};

}  // namespace vins_estimator
