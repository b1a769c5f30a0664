#include "vins_estimator/sliding_window.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace vins_estimator {

namespace {
// Repropagate a preintegration when the estimated bias has moved this far from its linearization point.
constexpr double kRepropagateBa = 0.1, kRepropagateBg = 0.01;
}  // namespace

void setPose(double* block, const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  Eigen::Map<Eigen::Vector3d> position(block);
  Eigen::Map<Eigen::Quaterniond> rotation(block + 3);
  position = p;
  rotation = q.normalized();
}

SlidingWindow::SlidingWindow(int window_size, const vins_core::StereoCalib& calib) {
  const int frames = window_size + 1;
  capacity_ = frames;
  blocks_.assign(kFrameSize * frames + 15, 0.0);
  stamp_.assign(frames, 0);
  gyro_.assign(frames, Eigen::Vector3d::Zero());
  frame_td_.assign(frames, 0.0);
  pre_.resize(frames);
  for (int c = 0; c < 2; ++c) {
    const vins_core::CameraCalib& cam = c == 0 ? calib.cam0 : calib.cam1;
    setPose(extrinsic(c), cam.p_b_c(), Eigen::Quaterniond(cam.R_b_c()));
  }
  clear();
}

NavState SlidingWindow::state(int k) const {
  NavState s;
  s.t_ns = stamp_[k];
  s.p = Eigen::Map<const Eigen::Vector3d>(pose(k));
  s.q = Eigen::Map<const Eigen::Quaterniond>(pose(k) + 3);
  s.v = Eigen::Map<const Eigen::Vector3d>(speedBias(k));
  s.b_a = Eigen::Map<const Eigen::Vector3d>(speedBias(k) + 3);
  s.b_g = Eigen::Map<const Eigen::Vector3d>(speedBias(k) + 6);
  return s;
}

Eigen::Matrix4d SlidingWindow::extrinsicMatrix(int cam) const {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = Eigen::Map<const Eigen::Quaterniond>(extrinsic(cam) + 3).toRotationMatrix();
  T.topRightCorner<3, 1>() = Eigen::Map<const Eigen::Vector3d>(extrinsic(cam));
  return T;
}

WindowPoses SlidingWindow::poses(int idx) const {
  WindowPoses w;
  for (int k = 0; k <= idx; ++k) {
    w.p.push_back(Eigen::Map<const Eigen::Vector3d>(pose(k)));
    w.R.push_back(Eigen::Map<const Eigen::Quaterniond>(pose(k) + 3).toRotationMatrix());
  }
  for (int c = 0; c < 2; ++c) {
    const Eigen::Matrix4d T = extrinsicMatrix(c);
    w.R_b_c[c] = T.topLeftCorner<3, 3>();
    w.p_b_c[c] = T.topRightCorner<3, 1>();
  }
  return w;
}

bool SlidingWindow::finite(int idx) const {
  for (int k = 0; k <= idx; ++k) {
    for (int i = 0; i < kFrameSize; ++i)
      if (!std::isfinite(pose(k)[i])) return false;
  }
  return true;
}

void SlidingWindow::predict(int idx, const Eigen::Vector3d& g_w) {
  const NavState s = state(idx - 1);
  const ImuPreintegration& p = *pre_[idx];
  const double T = p.sum_dt;
  const Eigen::Matrix3d R = s.q.toRotationMatrix();
  const Eigen::Vector3d pj = s.p + s.v * T - 0.5 * g_w * T * T + R * p.delta_p;
  const Eigen::Vector3d vj = s.v - g_w * T + R * p.delta_v;
  setPose(pose(idx), pj, s.q * p.delta_q);
  std::copy_n(speedBias(idx - 1), 9, speedBias(idx));
  Eigen::Map<Eigen::Vector3d>(speedBias(idx)) = vj;
}

int SlidingWindow::repropagateIfBiasMoved(int idx) {
  int n = 0;
  for (int k = 1; k <= idx; ++k) {
    if (!pre_[k]) continue;
    const Eigen::Map<const Eigen::Vector3d> ba(speedBias(k - 1) + 3), bg(speedBias(k - 1) + 6);
    if ((ba - pre_[k]->linearized_ba).norm() <= kRepropagateBa &&
        (bg - pre_[k]->linearized_bg).norm() <= kRepropagateBg)
      continue;
    pre_[k]->repropagate(ba, bg);  // the first-order bias correction no longer holds: re-run eqs. 21-23
    ++n;
  }
  return n;
}

void SlidingWindow::clear() {
  n_ = 0;
  for (auto& p : pre_) p.reset();
  for (int k = 0; k < capacity_; ++k) {
    setPose(pose(k), Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity());
    std::fill_n(speedBias(k), 9, 0.0);
  }
}

void SlidingWindow::copyFrame(int from, int to) {
  std::copy_n(pose(from), kFrameSize, pose(to));
}

void SlidingWindow::dropOldest() {
  const int idx = n_ - 1;
  for (int k = 0; k < idx; ++k) {
    copyFrame(k + 1, k);
    stamp_[k] = stamp_[k + 1];
    gyro_[k] = gyro_[k + 1];
    frame_td_[k] = frame_td_[k + 1];
    pre_[k] = std::move(pre_[k + 1]);
  }
  pre_[0].reset();
  pre_[idx].reset();
  n_ = idx;
}

void SlidingWindow::dropSecondNewest() {
  const int idx = n_ - 1;
  pre_[idx - 1]->append(*pre_[idx]);  // the interval now reaches the newest frame
  copyFrame(idx, idx - 1);
  stamp_[idx - 1] = stamp_[idx];
  gyro_[idx - 1] = gyro_[idx];
  frame_td_[idx - 1] = frame_td_[idx];
  pre_[idx].reset();
  n_ = idx;
}

}  // namespace vins_estimator
