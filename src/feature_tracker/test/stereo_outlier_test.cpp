// Stereo geometry of the front end: eq. 9 essential matrix, eqs. 10-14 epipolar distance in pixels (a match moved
// 3 px off its line is rejected), eqs. 6-7 prediction, and fundamental-matrix RANSAC against injected outliers.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "vins_core/camera_model.h"
#include "feature_tracker/outlier_rejector.h"
#include "feature_tracker/stereo_matcher.h"
#include "feature_tracker/tracker_config.h"
#include "test_util.h"

using namespace feature_tracker;
using ft_test::eurocConfig;

namespace {

struct StereoPoint {
  Eigen::Vector2d left_uv, right_uv;
  Eigen::Vector3d left_norm, right_norm;
};

// Random 3D points in front of the left camera that both cameras see.
std::vector<StereoPoint> stereoPoints(int n, unsigned seed) {
  const TrackerConfig& cfg = eurocConfig();
  const auto cl = vins_core::makeCameraModel(cfg.calib.cam0), cr = vins_core::makeCameraModel(cfg.calib.cam1);
  const Eigen::Matrix4d T = cfg.calib.T_c1_c0();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 751), v(0, 479), depth(1.0, 12.0);
  std::vector<StereoPoint> out;
  while (static_cast<int>(out.size()) < n) {
    StereoPoint s;
    s.left_uv = Eigen::Vector2d(u(rng), v(rng));
    const Eigen::Vector3d ray = cl->liftRay(s.left_uv);
    const Eigen::Vector3d p_r = T.topLeftCorner<3, 3>() * (depth(rng) / ray.z() * ray) + T.topRightCorner<3, 1>();
    if (!cr->project(p_r, &s.right_uv) || !cr->inImage(s.right_uv)) continue;
    s.left_norm = ray / ray.z();
    s.right_norm = p_r / p_r.z();
    out.push_back(s);
  }
  return out;
}

}  // namespace

TEST(Epipolar, EssentialMatrixFromTheExtrinsicsAnnihilatesTrueMatches) {
  const TrackerConfig& cfg = eurocConfig();
  const EpipolarChecker epi(cfg.calib.T_c1_c0(), cfg.calib.cam1.meanFocal());
  double worst_alg = 0, worst_px = 0;
  for (const StereoPoint& s : stereoPoints(300, 1)) {
    worst_alg = std::max(worst_alg, std::abs(s.right_norm.dot(epi.essential() * s.left_norm)));  // p_r^T E p_l
    worst_px = std::max(worst_px, epi.distancePx(s.left_norm, s.right_norm));
  }
  std::printf("[ measured ] true matches: worst |p_r^T E p_l| %.3g, worst epipolar distance %.3g px\n", worst_alg,
              worst_px);
  EXPECT_LT(worst_alg, 1e-12);
  EXPECT_LT(worst_px, 1e-9);
}

TEST(Epipolar, RejectsAMatchMovedThreePixelsOffItsLine) {
  const TrackerConfig& cfg = eurocConfig();
  const auto cr = vins_core::makeCameraModel(cfg.calib.cam1);
  const EpipolarChecker epi(cfg.calib.T_c1_c0(), cfg.calib.cam1.meanFocal());
  const double max_px = cfg.epipolar_max_px;
  ASSERT_LT(max_px, 3.0);
  int rejected = 0, accepted_true = 0, n = 0;
  double min_moved = 1e9, max_moved = 0;
  for (const StereoPoint& s : stereoPoints(200, 2)) {
    // The epipolar line on the right normalized plane: l = E p_l = (a, b, c); unit normal (a, b)/|(a, b)|.
    const Eigen::Vector3d l = epi.essential() * s.left_norm;
    const Eigen::Vector2d normal = l.head<2>().normalized();
    // Move 3 px (in the undistorted right image) perpendicular to the line, then back to the distorted pixel.
    const Eigen::Vector2d moved_xy = s.right_norm.head<2>() + normal * (3.0 / cfg.calib.cam1.meanFocal());
    const Eigen::Vector2d moved_uv = cr->projectNormalized(moved_xy);
    Eigen::Vector3d lifted;
    ASSERT_TRUE(cr->liftNormalized(moved_uv, &lifted));
    const double d = epi.distancePx(s.left_norm, lifted);
    min_moved = std::min(min_moved, d);
    max_moved = std::max(max_moved, d);
    rejected += d >= max_px ? 1 : 0;  // eq. 14
    accepted_true += epi.distancePx(s.left_norm, s.right_norm) < max_px ? 1 : 0;
    ++n;
  }
  std::printf("[ measured ] moved 3 px: epipolar distance %.4f..%.4f px, %d/%d rejected; true matches accepted "
              "%d/%d\n",
              min_moved, max_moved, rejected, n, accepted_true, n);
  EXPECT_EQ(rejected, n);
  EXPECT_EQ(accepted_true, n);
  EXPECT_NEAR(min_moved, 3.0, 0.05);
  EXPECT_NEAR(max_moved, 3.0, 0.05);
}

TEST(StereoPrediction, OffsetOfEq7MovesAlongTheBaseline) {
  const TrackerConfig& cfg = eurocConfig();
  const auto cl = vins_core::makeCameraModel(cfg.calib.cam0), cr = vins_core::makeCameraModel(cfg.calib.cam1);
  const StereoMatcher m(cl, cr, cfg.calib.T_c1_c0(), 0.9, 1.5);
  const Eigen::Vector3d t = cfg.calib.T_c1_c0().topRightCorner<3, 1>();
  const cv::Point2f l(300, 200);
  const cv::Point2f off = m.predict(l, 20.0) - m.predictRotationOnly(l);
  const Eigen::Vector2d expected = 0.9 * 20.0 * (t / t.norm()).head<2>();
  EXPECT_NEAR(off.x, expected.x(), 1e-4);
  EXPECT_NEAR(off.y, expected.y(), 1e-4);
  EXPECT_LT(off.x, -17.0);  // EuRoC: the right camera sits at +x, points move left in its image
  // Eq. 6 alone is exact for points at infinity.
  for (const StereoPoint& s : stereoPoints(50, 3)) {
    const Eigen::Vector3d ray = cl->liftRay(s.left_uv);
    Eigen::Vector2d far_uv;
    ASSERT_TRUE(cr->project(cfg.calib.T_c1_c0().topLeftCorner<3, 3>() * ray, &far_uv));
    const cv::Point2f p = m.predictRotationOnly(cv::Point2f(s.left_uv.x(), s.left_uv.y()));
    EXPECT_NEAR(p.x, far_uv.x(), 1e-3);
    EXPECT_NEAR(p.y, far_uv.y(), 1e-3);
  }
}

TEST(FundamentalRansac, RemovesAtLeast95PercentOfInjectedOutliers) {
  // Two views of a 3D scene with general motion, pixel noise 0.3 px, 25 % of the matches replaced by outliers
  // displaced 5-60 px in a random direction.
  const vins_core::CameraCalib c = ft_test::pinhole752x480(458);
  const auto cam = vins_core::makeCameraModel(c);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uni(-1.0, 1.0), depth(2.0, 10.0), mag(5.0, 60.0), ang(0, 2 * M_PI);
  std::normal_distribution<double> noise(0.0, 0.3);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.08, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(0.3, -0.05, 0.1);
  std::vector<cv::Point2f> a, b;
  std::vector<bool> is_outlier;
  int n_out = 0;
  while (a.size() < 300) {
    const Eigen::Vector3d p(uni(rng) * 4, uni(rng) * 3, depth(rng));
    Eigen::Vector2d ua, ub;
    if (!cam->project(p, &ua) || !cam->project(R * p + t, &ub) || !cam->inImage(ua) || !cam->inImage(ub)) continue;
    const bool out = a.size() % 4 == 0;
    if (out) {
      const double th = ang(rng), m = mag(rng);
      ub += m * Eigen::Vector2d(std::cos(th), std::sin(th));
      ++n_out;
    }
    a.emplace_back(ua.x() + noise(rng), ua.y() + noise(rng));
    b.emplace_back(ub.x() + noise(rng), ub.y() + noise(rng));
    is_outlier.push_back(out);
  }
  const std::vector<bool> keep = fundamentalInliers(a, b, eurocConfig().F_threshold);
  int removed_out = 0, kept_in = 0;
  for (size_t i = 0; i < keep.size(); ++i) {
    if (is_outlier[i] && !keep[i]) ++removed_out;
    if (!is_outlier[i] && keep[i]) ++kept_in;
  }
  const int n_in = static_cast<int>(a.size()) - n_out;
  std::printf("[ measured ] F-RANSAC: removed %d/%d outliers (%.1f %%), kept %d/%d inliers (%.1f %%)\n", removed_out,
              n_out, 100.0 * removed_out / n_out, kept_in, n_in, 100.0 * kept_in / n_in);
  EXPECT_GE(removed_out, 0.95 * n_out);
  EXPECT_GE(kept_in, 0.90 * n_in);
}

TEST(FundamentalRansac, KeepsEverythingWhenTooFewPoints) {
  const std::vector<cv::Point2f> a(5, cv::Point2f(1, 2)), b(5, cv::Point2f(3, 4));
  const std::vector<bool> keep = fundamentalInliers(a, b, 1.0);
  EXPECT_EQ(keep, std::vector<bool>(5, true));
}
