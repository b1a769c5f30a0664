// Paper 2.3: stereo points -> PnP-RANSAC -> eqs. 28-29 -> gyro bias -> eqs. 30-36 -> gravity-aligned world.
#include "vins_estimator/initializer.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <sstream>

#include "vins_estimator/math_utils.h"

namespace vins_estimator {

namespace {

// Position noise of a PnP pose against the stereo-metric map [m] (weights eq. 36, see solveVelocityGravity).
constexpr double kPnpPositionSigma = 0.005;
// solveGyroBiasTd's prior on dtd: (rotation noise of a PnP pair / sigma of dtd)^2 = (2e-3 rad / 0.063 s)^2, about
// the +-0.1 s that td may take. A pair whose rotation rate changes by 0.5 rad/s (a fast flight) outweighs it
// 250-fold; a still start leaves dtd at 0.
constexpr double kTdPriorWeight = 1e-3;
constexpr double kMaxInitTdCorrection = 0.05;  // [s] a larger one is not trusted (|td| is limited to 0.1 s)

struct CamPose {  // left camera k in C0
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

// PnP on the normalized plane (K = I): RANSAC with EPnP hypotheses (Lepetit et al. 2009), then iterative
// refinement on the inliers. Returns the inlier count (0 on failure); pose is C0 <- Ck.
int solvePnp(const std::vector<Eigen::Vector3d>& X_c0, const std::vector<Eigen::Vector2d>& xy, double thresh_norm,
             const CamPose& guess, CamPose* pose) {
  if (X_c0.size() < 6) return 0;
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (size_t i = 0; i < X_c0.size(); ++i) {
    obj.emplace_back(X_c0[i].x(), X_c0[i].y(), X_c0[i].z());
    img.emplace_back(xy[i].x(), xy[i].y());
  }
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  // Guess: Ck <- C0 from the previous frame (the motion between window frames is small).
  const Eigen::Matrix3d R_ck_c0 = guess.R.transpose();
  const Eigen::Vector3d t_ck_c0 = -R_ck_c0 * guess.t;
  cv::Mat R_cv, rvec, tvec;
  cv::eigen2cv(R_ck_c0, R_cv);
  cv::Rodrigues(R_cv, rvec);
  cv::eigen2cv(t_ck_c0, tvec);
  std::vector<int> inliers;
  const bool ok = cv::solvePnPRansac(obj, img, K, cv::noArray(), rvec, tvec, true, 100, thresh_norm, 0.99,
                                     inliers, cv::SOLVEPNP_ITERATIVE);
  if (!ok || inliers.size() < 6) return 0;
  std::vector<cv::Point3d> obj_in;
  std::vector<cv::Point2d> img_in;
  for (int i : inliers) {
    obj_in.push_back(obj[i]);
    img_in.push_back(img[i]);
  }
  cv::solvePnP(obj_in, img_in, K, cv::noArray(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
  cv::Rodrigues(rvec, R_cv);
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  cv::cv2eigen(R_cv, R);
  cv::cv2eigen(tvec, t);
  if (!R.allFinite() || !t.allFinite()) return 0;
  pose->R = R.transpose();
  pose->t = -R.transpose() * t;
  return static_cast<int>(inliers.size());
}

// The pair (k-1, k)'s rotation residual of the gyro-bias solves: gamma_k(b_g + d) ~= gamma (x) [1, J d / 2], so
// r = 2 vec(gamma^-1 (x) q_bk-1_bk) = J_theta_bg d; J_theta_bg into *J.
Eigen::Vector3d rotationResidual(const std::vector<Eigen::Matrix3d>& R_c0_b,
                                 const std::vector<ImuPreintegration*>& pre, size_t k, Eigen::Matrix3d* J) {
  const Eigen::Quaterniond q_ij(R_c0_b[k - 1].transpose() * R_c0_b[k]);
  *J = pre[k]->jacobian.block<3, 3>(kTheta, kBg);
  return 2.0 * (pre[k]->delta_q.inverse() * q_ij).vec();
}

// Body rate at frame k (bias removed): the first sample of the interval leaving k, or the last one reaching it.
Eigen::Vector3d bodyRate(const std::vector<ImuPreintegration*>& pre, size_t k) {
  const ImuPreintegration* p = k + 1 < pre.size() ? pre[k + 1] : pre[k];
  const Eigen::Vector3d g = k + 1 < pre.size() || p->gyr_buf.empty() ? p->linearized_gyr : p->gyr_buf.back();
  return g - p->linearized_bg;
}

}  // namespace

Eigen::Vector3d Initializer::solveGyroBias(const std::vector<Eigen::Matrix3d>& R_c0_b,
                                           const std::vector<ImuPreintegration*>& pre) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (size_t k = 1; k < R_c0_b.size(); ++k) {
    Eigen::Matrix3d J;
    const Eigen::Vector3d r = rotationResidual(R_c0_b, pre, k, &J);
    A += J.transpose() * J;
    b += J.transpose() * r;
  }
  return A.ldlt().solve(b);
}

Initializer::GyroBiasTd Initializer::solveGyroBiasTd(const std::vector<Eigen::Matrix3d>& R_c0_b,
                                                     const std::vector<ImuPreintegration*>& pre, double td_weight) {
  Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
  Eigen::Vector4d b = Eigen::Vector4d::Zero();
  A(3, 3) = td_weight;
  std::vector<Eigen::Matrix<double, 3, 4>> Js;
  std::vector<Eigen::Vector3d> rs;
  for (size_t k = 1; k < R_c0_b.size(); ++k) {
    Eigen::Matrix3d J_bg;
    const Eigen::Vector3d r = rotationResidual(R_c0_b, pre, k, &J_bg);
    Eigen::Matrix<double, 3, 4> J;
    J.leftCols<3>() = J_bg;
    J.col(3) = bodyRate(pre, k) - pre[k]->delta_q.toRotationMatrix().transpose() * bodyRate(pre, k - 1);
    A += J.transpose() * J;
    b += J.transpose() * r;
    Js.push_back(J);
    rs.push_back(r);
  }
  const Eigen::LDLT<Eigen::Matrix4d> ldlt(A);
  const Eigen::Vector4d x = ldlt.solve(b);
  GyroBiasTd out;
  out.dbg = x.head<3>();
  out.dtd = x(3);
  const int dof = 3 * static_cast<int>(rs.size()) - 4;
  double sq = 0.0;
  for (size_t k = 0; k < rs.size(); ++k) sq += (rs[k] - Js[k] * x).squaredNorm();
  const double var_r = dof > 0 ? sq / dof : std::numeric_limits<double>::infinity();
  out.dtd_sigma = std::sqrt(var_r * ldlt.solve(Eigen::Vector4d::UnitW())(3));
  return out;
}

double Initializer::solveVelocityGravity(const std::vector<Eigen::Matrix3d>& R_c0_b,
                                         const std::vector<Eigen::Vector3d>& p_c0_b,
                                         const std::vector<ImuPreintegration*>& pre,
                                         std::vector<Eigen::Vector3d>* v_b, Eigen::Vector3d* g_c0,
                                         const Eigen::Vector3d* fixed_gravity) {
  const int frames = static_cast<int>(R_c0_b.size());
  const bool solve_g = fixed_gravity == nullptr;
  const int dim = 3 * frames + (solve_g ? 3 : 0);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(dim, dim);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(dim);
  std::vector<Eigen::Matrix<double, 6, 9>> Hs;
  std::vector<Eigen::Matrix<double, 6, 1>> zs;
  std::vector<Eigen::Matrix<double, 6, 6>> Ws;
  for (int k = 0; k + 1 < frames; ++k) {
    const ImuPreintegration& p = *pre[k + 1];
    const double dt = p.sum_dt;
    const Eigen::Matrix3d R_bk_c0 = R_c0_b[k].transpose();
    // Eq. 34: H for s_Ik = [v_k, v_k+1, g] (eq. 35); eq. 33: z.
    Eigen::Matrix<double, 6, 9> H = Eigen::Matrix<double, 6, 9>::Zero();
    H.block<3, 3>(0, 0) = -dt * Eigen::Matrix3d::Identity();
    H.block<3, 3>(0, 6) = 0.5 * dt * dt * R_bk_c0;
    H.block<3, 3>(3, 0) = -Eigen::Matrix3d::Identity();
    H.block<3, 3>(3, 3) = R_bk_c0 * R_c0_b[k + 1];
    H.block<3, 3>(3, 6) = dt * R_bk_c0;
    Eigen::Matrix<double, 6, 1> z;
    z.head<3>() = p.delta_p - R_bk_c0 * (p_c0_b[k + 1] - p_c0_b[k]);
    z.tail<3>() = p.delta_v;
    if (!solve_g) z -= H.rightCols<3>() * (*fixed_gravity);
    Hs.push_back(H);
    zs.push_back(z);
    // Eq. 36 weighted by the inverse covariance of z: the preintegration covariance of (alpha, beta) plus the
    // PnP position noise of both frames on the alpha rows. Unweighted, millimetre position noise divided by
    // dt^2 would swamp gravity in the alpha rows.
    Eigen::Matrix<double, 6, 6> cov = p.covariance.topLeftCorner<6, 6>();
    cov.topLeftCorner<3, 3>() += 2.0 * kPnpPositionSigma * kPnpPositionSigma * Eigen::Matrix3d::Identity();
    const Eigen::Matrix<double, 6, 6> W = cov.inverse();
    Ws.push_back(W);
    const int cols = solve_g ? 9 : 6;
    const Eigen::MatrixXd Hk = H.leftCols(cols);
    const Eigen::MatrixXd HtH = Hk.transpose() * W * Hk;
    const Eigen::VectorXd Htz = Hk.transpose() * W * z;
    int idx[3] = {3 * k, 3 * (k + 1), 3 * frames};
    for (int a = 0; a < cols / 3; ++a) {
      b.segment<3>(idx[a]) += Htz.segment<3>(3 * a);
      for (int c = 0; c < cols / 3; ++c) A.block<3, 3>(idx[a], idx[c]) += HtH.block<3, 3>(3 * a, 3 * c);
    }
  }
  const Eigen::VectorXd x = A.ldlt().solve(b);
  v_b->resize(frames);
  for (int k = 0; k < frames; ++k) (*v_b)[k] = x.segment<3>(3 * k);
  *g_c0 = solve_g ? Eigen::Vector3d(x.tail<3>()) : *fixed_gravity;
  double sq = 0.0;
  for (int k = 0; k + 1 < frames; ++k) {
    Eigen::Matrix<double, 9, 1> s;
    s << (*v_b)[k], (*v_b)[k + 1], (solve_g ? *g_c0 : Eigen::Vector3d::Zero());
    const Eigen::Matrix<double, 6, 1> e = zs[k] - Hs[k] * s;
    sq += e.dot(Ws[k] * e);
  }
  return frames > 1 ? std::sqrt(sq / (6.0 * (frames - 1))) : 0.0;
}

namespace {

// The stereo rig in the left camera's frame: T_c1_c0 from the extrinsics and the two projection matrices of a pair.
struct StereoRig {
  Eigen::Matrix3d R_c1_c0;
  Eigen::Vector3d t_c1_c0;
  Eigen::Matrix<double, 3, 4> P_left, P_right;
};

StereoRig stereoRig(const Eigen::Matrix3d R_b_c[2], const Eigen::Vector3d p_b_c[2]) {
  StereoRig rig;
  rig.R_c1_c0 = R_b_c[1].transpose() * R_b_c[0];
  rig.t_c1_c0 = R_b_c[1].transpose() * (p_b_c[0] - p_b_c[1]);
  rig.P_left = Eigen::Matrix<double, 3, 4>::Zero();
  rig.P_left.leftCols<3>().setIdentity();
  rig.P_right << rig.R_c1_c0, rig.t_c1_c0;
  return rig;
}

// The landmarks seen by both cameras of frame k and not mapped yet, triangulated from that pair (eq. 15: metric
// scale from the stereo baseline) into C0 through the pose of frame k.
void addStereoPoints(const FeatureManager& fm, int k, const StereoRig& rig, const InitializerOptions& opt,
                     const std::vector<CamPose>& cams, std::map<int, Eigen::Vector3d>* points) {
  for (const auto& kv : fm.landmarks()) {
    const Landmark& lm = kv.second;
    if (lm.start_frame > k || lm.endFrame() < k || points->count(lm.id)) continue;
    const FeatureObservation& o = lm.obs[k - lm.start_frame];
    if (!o.has_right) continue;
    Eigen::Vector3d X_ck;
    if (triangulateChecked({{rig.P_left, o.left.head<2>()}, {rig.P_right, o.right.head<2>()}}, opt.checks, &X_ck) !=
        TriangulationStatus::kOk)
      continue;
    (*points)[lm.id] = cams[k].R * X_ck + cams[k].t;
  }
}

// Left camera poses in C0 frame by frame: PnP against the stereo map, which grows with each frame's new pairs (they
// carry the chain through a moving window). Empty on success, else the reason.
std::string chainPnp(const FeatureManager& fm, int frames, const StereoRig& rig, const InitializerOptions& opt,
                     std::map<int, Eigen::Vector3d>* points, std::vector<CamPose>* cams, InitAttempt* attempt) {
  addStereoPoints(fm, 0, rig, opt, *cams, points);
  std::ostringstream s;
  if (static_cast<int>(points->size()) < opt.min_features) {
    s << "too few stereo points in the first frame (" << points->size() << " < " << opt.min_features << ")";
    return s.str();
  }
  int min_inliers = 1 << 30;
  for (int k = 1; k < frames; ++k) {
    std::vector<Eigen::Vector3d> X;
    std::vector<Eigen::Vector2d> xy;
    for (const auto& kv : fm.landmarks()) {
      const Landmark& lm = kv.second;
      if (lm.start_frame > k || lm.endFrame() < k) continue;
      auto it = points->find(lm.id);
      if (it == points->end()) continue;
      X.push_back(it->second);
      xy.push_back(lm.obs[k - lm.start_frame].left.head<2>());
    }
    const int inl = solvePnp(X, xy, opt.pnp_reproj_px / opt.focal, (*cams)[k - 1], &(*cams)[k]);
    min_inliers = std::min(min_inliers, inl);
    attempt->pnp_inliers = min_inliers;
    if (inl < opt.min_pnp_inliers) {
      s << "PnP failed in window frame " << k << " (" << inl << " inliers of " << X.size() << ")";
      return s.str();
    }
    addStereoPoints(fm, k, rig, opt, *cams, points);
  }
  return "";
}

// Refinement: re-triangulate every map point over all its left and right observations with these poses
// (eq. 15, multi-view), then re-solve every pose against that map, frame 0 included. A stereo-pair map is
// noisy and centred on the baseline rather than on the left camera; holding frame 0 at identity while the
// others are solved against it biases the relative positions by centimetres.
std::string refineMapAndPoses(const FeatureManager& fm, int frames, const StereoRig& rig,
                              const InitializerOptions& opt, std::map<int, Eigen::Vector3d>* points,
                              std::vector<CamPose>* cams, InitAttempt* attempt) {
  for (auto& kv : *points) {
    const Landmark& lm = fm.landmarks().at(kv.first);
    std::vector<TriangulationView> views;
    for (size_t o = 0; o < lm.obs.size(); ++o) {
      const int k = lm.start_frame + static_cast<int>(o);
      if (k >= frames) break;
      const CamPose& c = (*cams)[k];
      const Eigen::Matrix3d R_c0_c1 = c.R * rig.R_c1_c0.transpose();
      views.push_back({projectionMatrix(c.R, c.t), lm.obs[o].left.head<2>()});
      if (lm.obs[o].has_right)
        views.push_back({projectionMatrix(R_c0_c1, c.t - R_c0_c1 * rig.t_c1_c0), lm.obs[o].right.head<2>()});
    }
    Eigen::Vector3d X;
    if (triangulateChecked(views, opt.checks, &X) == TriangulationStatus::kOk) kv.second = X;
  }
  int min_inliers = 1 << 30;
  for (int k = 0; k < frames; ++k) {
    std::vector<Eigen::Vector3d> X;
    std::vector<Eigen::Vector2d> xy;
    for (const auto& kv : *points) {
      const Landmark& lm = fm.landmarks().at(kv.first);
      if (lm.start_frame > k || lm.endFrame() < k) continue;
      X.push_back(kv.second);
      xy.push_back(lm.obs[k - lm.start_frame].left.head<2>());
    }
    CamPose refined;
    const int inl = solvePnp(X, xy, opt.pnp_reproj_px / opt.focal, (*cams)[k], &refined);
    if (inl < opt.min_pnp_inliers) {
      std::ostringstream s;
      s << "PnP refinement failed in window frame " << k << " (" << inl << " inliers of " << X.size() << ")";
      return s.str();
    }
    (*cams)[k] = refined;
    min_inliers = std::min(min_inliers, inl);
  }
  attempt->pnp_inliers = min_inliers;
  return "";
}

// World: z along W g (opposite to gravity), yaw of the first body frame zero, first body at the origin.
void gravityAlignedWorld(int frames, const Eigen::Vector3d& g_c0, InitSolution* out) {
  const Eigen::Matrix3d R1 =
      Eigen::Quaterniond::FromTwoVectors(g_c0.normalized(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const double yaw = yawPitchRoll(R1 * out->R_c0_b[0]).x();
  out->R_w_c0 = rotationFromYawPitchRoll(Eigen::Vector3d(-yaw, 0, 0)) * R1;
  out->R_w_b.resize(frames);
  out->p_w_b.resize(frames);
  out->v_w_b.resize(frames);
  for (int k = 0; k < frames; ++k) {
    out->R_w_b[k] = out->R_w_c0 * out->R_c0_b[k];
    out->p_w_b[k] = out->R_w_c0 * (out->p_c0_b[k] - out->p_c0_b[0]);
    out->v_w_b[k] = out->R_w_b[k] * out->v_b[k];
  }
}

}  // namespace

// Eqs. 28-36 on the visual poses: body poses in C0, gyro bias, velocities and gravity, the accelerometer bias
// along gravity. Empty on success, else the reason.
std::string Initializer::alignInertial(const std::vector<Eigen::Matrix3d>& R_c0_c,
                                       const std::vector<Eigen::Vector3d>& p_c0_c, std::vector<ImuPreintegration*>& pre,
                                       const Eigen::Matrix3d R_b_c[2], const Eigen::Vector3d p_b_c[2],
                                       InitSolution* out, InitAttempt* attempt) const {
  const int frames = static_cast<int>(R_c0_c.size());
  // Eqs. 28-29: body poses in C0 from the left camera poses.
  out->R_c0_b.resize(frames);
  out->p_c0_b.resize(frames);
  for (int k = 0; k < frames; ++k) {
    out->R_c0_b[k] = R_c0_c[k] * R_b_c[0].transpose();
    out->p_c0_b[k] = p_c0_c[k] - out->R_c0_b[k] * p_b_c[0];
  }
  // Gyro bias, then repropagate so eq. 33 uses alpha and beta at the new bias. With estimate_td also td's correction,
  // for the estimator to judge (Estimator::refillForTd refills the window at a significant one); the solution keeps
  // the bias-only solve's bias, which for a td that is right has one unknown less to share the rotations with.
  const Eigen::Vector3d dbg = solveGyroBias(out->R_c0_b, pre);
  out->td_correction = out->td_correction_sigma = 0.0;
  if (opt_.estimate_td) {
    const GyroBiasTd x = solveGyroBiasTd(out->R_c0_b, pre, kTdPriorWeight);
    if (std::isfinite(x.dtd) && std::abs(x.dtd) <= kMaxInitTdCorrection) {
      out->td_correction = x.dtd;
      out->td_correction_sigma = x.dtd_sigma;
    }
  }
  out->b_g = pre[1]->linearized_bg + dbg;
  if (!out->b_g.allFinite()) return "gyro bias least squares is singular";
  for (int k = 1; k < frames; ++k) pre[k]->repropagate(pre[k]->linearized_ba, out->b_g);

  Eigen::Vector3d g_c0;
  const double residual = solveVelocityGravity(out->R_c0_b, out->p_c0_b, pre, &out->v_b, &g_c0);
  attempt->residual = residual;
  attempt->gravity_error = std::abs(g_c0.norm() - opt_.g_norm);
  if (!g_c0.allFinite()) return "velocity-gravity least squares is singular";
  if (attempt->gravity_error > opt_.max_gravity_error) {
    std::ostringstream s;
    s << "gravity magnitude " << g_c0.norm() << " m/s^2 off by " << attempt->gravity_error << " > "
      << opt_.max_gravity_error;
    return s.str();
  }
  // The estimated gravity also absorbs the unestimated accelerometer bias (R_c0_b b_a): its magnitude error is the
  // bias component along gravity, taken as the initial b_a. Velocities stay from the free solve: forcing |g| to
  // g_norm here would push that bias into them.
  out->g_c0 = g_c0;
  out->b_a = out->R_c0_b[0].transpose() * g_c0.normalized() * (g_c0.norm() - opt_.g_norm);
  for (int k = 1; k < frames; ++k) pre[k]->repropagate(out->b_a, out->b_g);
  return "";
}

bool Initializer::initialize(const FeatureManager& fm, int newest, std::vector<ImuPreintegration*>& pre,
                             const Eigen::Matrix3d R_b_c[2], const Eigen::Vector3d p_b_c[2], InitSolution* out,
                             InitAttempt* attempt) const {
  const int frames = newest + 1;
  auto fail = [&](const std::string& why) {
    attempt->result = InitResult::kFailed;
    attempt->reason = why;
    return false;
  };
  int in_newest = 0;
  for (const auto& kv : fm.landmarks())
    if (kv.second.start_frame <= newest && kv.second.endFrame() >= newest) ++in_newest;
  attempt->num_features = in_newest;
  attempt->parallax_px = fm.lastParallaxPx();
  if (in_newest < opt_.min_features) {
    std::ostringstream s;
    s << "too few features in the newest frame (" << in_newest << " < " << opt_.min_features << ")";
    return fail(s.str());
  }
  const StereoRig rig = stereoRig(R_b_c, p_b_c);
  std::map<int, Eigen::Vector3d> points;  // landmark id -> point in C0
  std::vector<CamPose> cams(frames);
  std::string why = chainPnp(fm, frames, rig, opt_, &points, &cams, attempt);
  if (why.empty()) why = refineMapAndPoses(fm, frames, rig, opt_, &points, &cams, attempt);
  if (!why.empty()) return fail(why);
  std::vector<Eigen::Matrix3d> R_c0_c(frames);
  std::vector<Eigen::Vector3d> p_c0_c(frames);
  for (int k = 0; k < frames; ++k) {
    R_c0_c[k] = cams[k].R;
    p_c0_c[k] = cams[k].t;
  }
  why = alignInertial(R_c0_c, p_c0_c, pre, R_b_c, p_b_c, out, attempt);
  if (!why.empty()) return fail(why);
  gravityAlignedWorld(frames, out->g_c0, out);
  for (int k = 0; k < frames; ++k)
    if (!out->R_w_b[k].allFinite() || !out->p_w_b[k].allFinite() || !out->v_w_b[k].allFinite())
      return fail("non-finite initial state");
  attempt->result = InitResult::kSuccess;
  std::ostringstream s;
  s << "initialized over " << frames << " frames";
  attempt->reason = s.str();
  return true;
}

}  // namespace vins_estimator
