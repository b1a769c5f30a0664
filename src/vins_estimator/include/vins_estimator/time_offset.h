// The camera-IMU time offset td in the window (estimate_td, td; camera stamp + td = IMU time): which visual
// residual an observation gives, its measurements shifted along the feature velocity (time_offset_factor.h), and
// the pooled TimeOffsetFactors with their blocks, for the local BA and the marginalization prior alike.
#pragma once

#include <ceres/loss_function.h>
#include <ceres/problem.h>

#include "vins_estimator/factor_pool.h"
#include "vins_estimator/factors/time_offset_factor.h"
#include "vins_estimator/feature_manager.h"
#include "vins_estimator/sliding_window.h"

namespace vins_estimator {

// Velocity of observation o of lm: the tracker's, or for the first point of a track (no previous point, velocity
// zero) the next observation's, so that new tracks' anchors are shifted too (else they pull td towards 0).
Eigen::Vector2d observationVelocity(const Landmark& lm, size_t o);
// Observation o of lm shifted to its frame's state time with a constant td (estimate_td false).
FeatureObservation shiftedObservation(const Landmark& lm, size_t o, double td);

// Observation o of lm (frame start_frame + o) as a residual: false when it gives none (the anchor without a right
// view). kind: kPair (o > 0, right view), kMono (o > 0), kSameFrame (o == 0).
bool visualResidual(const Landmark& lm, size_t o, VisualKind* kind, TdObservation* obs);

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
void addTimeOffsetResidual(ceres::Problem* problem, TimeOffsetFactorPools* pools, SlidingWindow& w,
                           const Landmark& lm, size_t o, double* depth, double sqrt_info, const FixedExtrinsics* ext,
                           ceres::LossFunction* loss);

}  // namespace vins_estimator
