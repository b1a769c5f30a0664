// The camera-IMU time offset td in the window (estimate_td, td; camera stamp + td = IMU time): which visual
// residual an observation gives, its measurements shifted along the feature velocity (time_offset_factor.h), and
// the pooled TimeOffsetFactors with their blocks, for the local BA and the marginalization prior alike.
#pragma once

#include <ceres/loss_function.h>
#include <ceres/problem.h>

#include "vins_estimator/ba_problem.h"
#include "vins_estimator/factor_pool.h"
#include "vins_estimator/factors/time_offset_factor.h"
#include "vins_estimator/feature_manager.h"
#include "vins_estimator/sliding_window.h"

namespace vins_estimator {

// The image-plane velocity that carries an observation to its frame's state time, predicted from the window's
// states rather than taken from the tracker: a point's tracked velocity is a difference of two noisy positions, one
// of them the observation it shifts, and that correlation biases td by ~sigma_px^2 / (dt |v|^2) (measured on
// estimator_test's flight, 0.05 px noise: +3.3 ms at 10 Hz, +7 ms at 20 Hz with td 0; 0.0 ms with noise-free
// velocities). For the left camera of frame j with body rate w_b = gyro - b_g, velocity v_w and the landmark at
// P_c in that camera: dP_c/dt = -w_c x P_c - R_c_b (R_b_w v_w + w_b x p_b_c), and d(x/z, y/z)/dt follows.
// Held constant during a solve (recomputed at each), as the tracker's velocities were. The per-frame terms are
// computed once in update() and the anchor's world point once per landmark (its observations are asked for in a
// row): the same products as per observation, so the same values, at ~1/10 of the cost.
// Not thread-safe: velocity() keeps the last landmark's anchor point.
class ImageMotion {
 public:
  ImageMotion() = default;
  ImageMotion(const SlidingWindow& w, int idx) { update(w, idx); }
  void update(const SlidingWindow& w, int idx);  // frames 0..idx as they stand
  // Velocity [1/s] of lm's left observation o (frame start_frame + o); zero when the point is not in front.
  Eigen::Vector2d velocity(const Landmark& lm, size_t o) const;
  double frameTd(int k) const { return frame_td_[k]; }  // the td frame k was re-stamped by
  bool empty() const { return frame_td_.empty(); }      // never updated
  // What observation o moved between its frame's state time and the image's with td: (td - td_k) x velocity.
  Eigen::Vector2d shift(const Landmark& lm, size_t o, double td) const;

 private:
  const Eigen::Vector3d& anchorPoint(const Landmark& lm) const;  // lm's anchor in the world (memo of the last)

  CameraPoses cams_;
  // Per frame, in cam0: the body rate R_c_b w_b and the velocity term R_c_b (R_b_w v_w + w_b x p_b_c).
  std::vector<Eigen::Vector3d> w_c_, v_c_;
  std::vector<double> frame_td_;
  struct AnchorMemo {  // keyed by what the point depends on (not the landmark's address, which is reused)
    int frame = -1;
    double inv_depth = 0.0;
    Eigen::Vector3d left = Eigen::Vector3d::Zero(), X = Eigen::Vector3d::Zero();
  };
  mutable AnchorMemo memo_;
};

// Observation o of lm shifted to its frame's state time with a constant td (estimate_td false: no shift unless td
// was changed after the frame came in).
FeatureObservation shiftedObservation(const ImageMotion& m, const Landmark& lm, size_t o, double td);

// Observation o of lm (frame start_frame + o) as a residual: false when it gives none (the anchor without a right
// view). kind: kPair (o > 0, right view), kMono (o > 0), kSameFrame (o == 0).
bool visualResidual(const ImageMotion& m, const Landmark& lm, size_t o, VisualKind* kind, TdObservation* obs);

// The blocks of a TimeOffsetFactor in its order, for the observation of window frame j of a landmark anchored in
// window frame i (with_ext: the extrinsics are blocks). Returns the count (at most 6).
int timeOffsetBlocks(VisualKind kind, SlidingWindow& w, int i, int j, bool with_ext, double* depth, double* out[6]);

// TimeOffsetFactors kept across solves, one pool per layout (see factor_pool.h).
class TimeOffsetFactorPools {
 public:
  void restart();
  TimeOffsetFactor* get(VisualKind kind, const TdObservation& obs, double sqrt_info, const FixedExtrinsics* ext);

 private:
  FactorPool<TimeOffsetFactor> pools_[3][2];  // [kind][fixed extrinsics]
};

// Observation o of lm as a pooled TimeOffsetFactor in the local BA (ext: fixed extrinsics, null when estimated).
void addTimeOffsetResidual(BaProblem* problem, TimeOffsetFactorPools* pools, SlidingWindow& w,
                           const ImageMotion& m, const Landmark& lm, size_t o, double* depth, double sqrt_info, const FixedExtrinsics* ext,
                           ceres::LossFunction* loss);

}  // namespace vins_estimator
