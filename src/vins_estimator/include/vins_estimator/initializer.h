// Stereo-inertial initialization (paper 2.3): stereo triangulation gives metric points, PnP-RANSAC gives every
// left camera pose, eqs. 28-29 give the body poses, a least squares on the preintegrated rotations gives the gyro
// bias (VINS-Mono), and the linear least squares of eqs. 30-36 gives the body velocities and gravity (no scale).
// The world frame has z opposite to gravity and the first body frame at the origin with zero yaw.
// Works without excitation: gravity is observable from the stereo-metric poses alone.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "vins_estimator/feature_manager.h"
#include "vins_estimator/imu_preintegration.h"
#include "vins_estimator/init_log.h"

namespace vins_estimator {

struct InitializerOptions {
  double focal = 460.0;             // [px]
  int min_features = 30;            // newest frame features, and PnP correspondences per frame
  double g_norm = 9.81;
  double max_gravity_error = 0.5;   // | |g_est| - g_norm | [m/s^2]
  double pnp_reproj_px = 2.0;       // RANSAC inlier threshold
  int min_pnp_inliers = 15;
  TriangulationChecks checks;
  // Also solve td's correction with the gyro bias (estimator.estimate_td): a wrong td at start turns the visual
  // rotations against the IMU's by omega * dtd, which the gyro bias alone would absorb (InitSolution::td_correction).
  bool estimate_td = false;
};

struct InitSolution {
  std::vector<Eigen::Matrix3d> R_w_b;
  std::vector<Eigen::Vector3d> p_w_b, v_w_b;
  Eigen::Vector3d b_g = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero();   // component along gravity only (from |g| - g_norm)
  Eigen::Vector3d g_c0 = Eigen::Vector3d::Zero();  // gravity (W g direction, eq. 30) in the first left camera
  Eigen::Matrix3d R_w_c0 = Eigen::Matrix3d::Identity();
  // estimate_td: td's correction seen in the window's rotations [s] and its standard deviation (solveGyroBiasTd);
  // the solution itself is for the frames' current stamps + td (the estimator refills the window when it is large).
  double td_correction = 0.0, td_correction_sigma = 0.0;
  // Intermediate results in the first left camera frame C0 (eqs. 28-29), for diagnostics and tests.
  std::vector<Eigen::Matrix3d> R_c0_b;
  std::vector<Eigen::Vector3d> p_c0_b, v_b;  // v_b: body velocities in their own body frame (eq. 30)
};

class Initializer {
 public:
  explicit Initializer(const InitializerOptions& o) : opt_(o) {}

  // `pre[k]` integrates frames k-1 -> k (pre[0] unused, may be null); its biases are the current guess and it is
  // repropagated with the estimated biases. R_b_c / p_b_c: both extrinsics.
  // Fills `attempt` (result, reason and numbers) whatever happens; returns true on success.
  bool initialize(const FeatureManager& fm, int newest, std::vector<ImuPreintegration*>& pre,
                  const Eigen::Matrix3d R_b_c[2], const Eigen::Vector3d p_b_c[2], InitSolution* out,
                  InitAttempt* attempt) const;

  // Steps, public for tests. Gyro bias by least squares (VINS-Mono): returns the correction to add.
  static Eigen::Vector3d solveGyroBias(const std::vector<Eigen::Matrix3d>& R_c0_b,
                                       const std::vector<ImuPreintegration*>& pre);
  // The same with td's correction dtd as a 4th unknown: the camera rotation of frame k is the body's at its stamp +
  // dtd, R_k Exp(w_k dtd), so each pair's residual gains (w_k+1 - dR^T w_k) dtd. td_weight: a prior pulling dtd to 0
  // (in rad^2/s^2 of the rotation residuals). dtd_sigma from the residuals' scatter: large where the rotation rate
  // hardly changes (a still or steady start), where td is not observable.
  struct GyroBiasTd {
    Eigen::Vector3d dbg = Eigen::Vector3d::Zero();
    double dtd = 0.0, dtd_sigma = 0.0;
  };
  static GyroBiasTd solveGyroBiasTd(const std::vector<Eigen::Matrix3d>& R_c0_b,
                                    const std::vector<ImuPreintegration*>& pre, double td_weight);
  // Eqs. 30-36: body velocities (own body frame) and gravity in C0; returns the RMS whitened residual.
  static double solveVelocityGravity(const std::vector<Eigen::Matrix3d>& R_c0_b,
                                     const std::vector<Eigen::Vector3d>& p_c0_b,
                                     const std::vector<ImuPreintegration*>& pre, std::vector<Eigen::Vector3d>* v_b,
                                     Eigen::Vector3d* g_c0, const Eigen::Vector3d* fixed_gravity = nullptr);

 private:
  // Eqs. 28-36 from the left camera poses in C0; empty on success, else the reason.
  std::string alignInertial(const std::vector<Eigen::Matrix3d>& R_c0_c, const std::vector<Eigen::Vector3d>& p_c0_c,
                            std::vector<ImuPreintegration*>& pre, const Eigen::Matrix3d R_b_c[2],
                            const Eigen::Vector3d p_b_c[2], InitSolution* out, InitAttempt* attempt) const;

  InitializerOptions opt_;
};

}  // namespace vins_estimator
