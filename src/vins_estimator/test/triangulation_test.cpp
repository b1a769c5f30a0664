// Eq. 15 multi-view DLT on noisy stereo observations: depth error bounds, and the sanity checks.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "vins_estimator/triangulation.h"

using namespace vins_estimator;

namespace {

struct Cam {
  Eigen::Matrix3d R;  // R_w_c
  Eigen::Vector3d p;  // p_w_c
};

// Stereo pairs (baseline 0.11 m along camera x) along a sideways path, all looking along +z.
std::vector<Cam> stereoRig(int frames, double step) {
  std::vector<Cam> cams;
  for (int k = 0; k < frames; ++k) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(0.02 * k, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const Eigen::Vector3d p(step * k, 0.01 * k, 0.0);
    cams.push_back({R, p});
    cams.push_back({R, p + R * Eigen::Vector3d(0.11, 0, 0)});
  }
  return cams;
}

std::vector<TriangulationView> observe(const std::vector<Cam>& cams, const Eigen::Vector3d& X, double sigma_norm,
                                       std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, sigma_norm);
  std::vector<TriangulationView> v;
  for (const auto& c : cams) {
    const Eigen::Vector3d pc = c.R.transpose() * (X - c.p);
    v.push_back({projectionMatrix(c.R, c.p), pc.head<2>() / pc.z() + Eigen::Vector2d(n(rng), n(rng))});
  }
  return v;
}

}  // namespace

TEST(Triangulation, ExactObservationsRecoverThePoint) {
  std::mt19937 rng(1);
  const auto cams = stereoRig(3, 0.1);
  const Eigen::Vector3d X(0.4, -0.3, 5.0);
  Eigen::Vector3d est;
  ASSERT_TRUE(triangulateDlt(observe(cams, X, 0.0, rng), &est));
  EXPECT_LT((est - X).norm(), 1e-9);
}

// 0.5 px noise at f = 460: a single stereo pair (0.11 m) and 5 stereo frames along 0.4 m. A stereo pair's depth
// error is sqrt(2) sigma z^2 / b (disparity noise), so its mean relative error is sqrt(2/pi) sqrt(2) sigma E[z] / b;
// the pair must match that theory and the multi-view solve must do far better.
TEST(Triangulation, NoisyMultiViewStereoDepthErrorBounds) {
  std::mt19937 rng(42);
  const double sigma = 0.5 / 460.0;
  std::uniform_real_distribution<double> ux(-1.5, 1.5), uz(2.0, 8.0);
  const auto pair = stereoRig(1, 0.0);
  const auto multi = stereoRig(5, 0.1);
  double sum_rel_pair = 0, sum_rel_multi = 0, max_rel_multi = 0, sum_z = 0;
  const int n = 400;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d X(ux(rng), 0.5 * ux(rng), uz(rng));
    Eigen::Vector3d a, b;
    ASSERT_TRUE(triangulateDlt(observe(pair, X, sigma, rng), &a));
    ASSERT_TRUE(triangulateDlt(observe(multi, X, sigma, rng), &b));
    const double rel_a = std::abs(a.z() - X.z()) / X.z(), rel_b = (b - X).norm() / X.z();
    sum_rel_pair += rel_a;
    sum_rel_multi += rel_b;
    sum_z += X.z();
    max_rel_multi = std::max(max_rel_multi, rel_b);
  }
  const double mean_pair = sum_rel_pair / n, mean_multi = sum_rel_multi / n;
  const double theory_pair = std::sqrt(2.0 / M_PI) * std::sqrt(2.0) * sigma * (sum_z / n) / 0.11;
  std::printf("mean relative depth error: stereo pair %.4f (theory %.4f), 5-frame stereo %.4f (max %.4f)\n",
              mean_pair, theory_pair, mean_multi, max_rel_multi);
  EXPECT_GT(mean_pair, 0.7 * theory_pair);
  EXPECT_LT(mean_pair, 1.3 * theory_pair);
  EXPECT_LT(mean_multi, 0.2 * mean_pair);
  EXPECT_LT(mean_multi, 0.012);
  EXPECT_LT(max_rel_multi, 0.06);
}

TEST(Triangulation, RejectsPointsBehindTheCameras) {
  std::mt19937 rng(3);
  const auto cams = stereoRig(3, 0.1);
  // Observations of a point behind every camera: DLT finds it there, the check refuses it.
  const Eigen::Vector3d X(0.2, 0.1, -4.0);
  std::vector<TriangulationView> v;
  for (const auto& c : cams) {
    const Eigen::Vector3d pc = c.R.transpose() * (X - c.p);
    v.push_back({projectionMatrix(c.R, c.p), pc.head<2>() / pc.z()});
  }
  Eigen::Vector3d est(0, 0, 0);
  TriangulationChecks checks;
  EXPECT_EQ(triangulateChecked(v, checks, &est), TriangulationStatus::kBehindCamera);
  EXPECT_EQ(est, Eigen::Vector3d::Zero());  // not written on failure
}

TEST(Triangulation, DepthParallaxAndReprojectionChecks) {
  std::mt19937 rng(4);
  TriangulationChecks checks;
  checks.min_depth = 0.1;
  checks.max_depth = 40.0;
  Eigen::Vector3d est;
  // Beyond max_depth.
  EXPECT_EQ(triangulateChecked(observe(stereoRig(3, 0.2), {0, 0, 60.0}, 0.0, rng), checks, &est),
            TriangulationStatus::kDepthOutOfRange);
  // Far point seen by one stereo pair only: 0.11 m / 35 m = 0.18 deg of parallax; with a 0.5 deg minimum refused.
  checks.min_ray_angle_deg = 0.5;
  EXPECT_EQ(triangulateChecked(observe(stereoRig(1, 0.0), {0, 0, 35.0}, 0.0, rng), checks, &est),
            TriangulationStatus::kLowParallax);
  checks.min_ray_angle_deg = 0.05;
  EXPECT_EQ(triangulateChecked(observe(stereoRig(1, 0.0), {0, 0, 35.0}, 0.0, rng), checks, &est),
            TriangulationStatus::kOk);
  // One observation 20 px off: the reprojection check catches it.
  auto v = observe(stereoRig(4, 0.1), {0.3, 0.2, 4.0}, 0.0, rng);
  v[3].xy.x() += 20.0 / 460.0;
  EXPECT_EQ(triangulateChecked(v, checks, &est), TriangulationStatus::kLargeReprojection);
  // Too few views.
  EXPECT_EQ(triangulateChecked({v[0]}, checks, &est), TriangulationStatus::kTooFewViews);
}
