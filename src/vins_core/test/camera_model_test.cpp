// Camera models: lift/project round trip over the whole image (< 1e-6 px) and analytic Jacobians against central
// differences, for pinhole-radtan (EuRoC cam0) and equidistant fisheye (TUM-VI-like calibration).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "vins_core/calibration.h"
#include "vins_core/camera_model.h"

using namespace vins_core;

namespace {

CameraCalib eurocCam0() {
  return loadCameraCalib(YamlConfig(std::string(VINS_SOURCE_DIR) + "/config/euroc/euroc_stereo_imu.yaml"), "cam0");
}

CameraCalib tumviFisheye() {  // TUM-VI cam0 (equidistant, 512x512, ~195 deg field of view)
  CameraCalib c;
  c.model = CameraModelType::kEquidistant;
  c.width = c.height = 512;
  c.fx = 190.97847715128717;
  c.fy = 190.9733070521226;
  c.cx = 254.93170605935475;
  c.cy = 256.8974428996504;
  c.dist = {0.0034823894022493434, 0.0007150348452162257, -0.0020532361418706202, 0.00020293673591811182};
  return c;
}

// Every pixel on a 2 px grid plus the image corners; returns the worst round-trip error in pixels.
double worstRoundTrip(const CameraModel& cam, int* n_points) {
  double worst = 0.0;
  *n_points = 0;
  auto check = [&](double u, double v) {
    const Eigen::Vector2d uv(u, v);
    const Eigen::Vector3d ray = cam.liftRay(uv);
    EXPECT_NEAR(ray.norm(), 1.0, 1e-12);
    Eigen::Vector2d back;
    ASSERT_TRUE(cam.project(ray, &back)) << "pixel " << u << " " << v;
    worst = std::max(worst, (back - uv).norm());
    ++*n_points;
  };
  for (double v = 0; v <= cam.height() - 1; v += 2.0)
    for (double u = 0; u <= cam.width() - 1; u += 2.0) check(u + 0.25, v + 0.75);
  check(0, 0);
  check(cam.width() - 1, 0);
  check(0, cam.height() - 1);
  check(cam.width() - 1, cam.height() - 1);
  return worst;
}

void checkJacobians(const CameraModel& cam, int trials, double max_angle) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> ang(-max_angle, max_angle), depth(0.5, 8.0);
  double worst = 0.0;
  for (int t = 0; t < trials; ++t) {
    const Eigen::Vector3d dir = Eigen::Vector3d(std::tan(ang(rng)), std::tan(ang(rng)), 1.0).normalized();
    const Eigen::Vector3d p = depth(rng) * dir;
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> J;
    ASSERT_TRUE(cam.project(p, &uv, &J));
    Eigen::Matrix<double, 2, 3> Jn;
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d dp = Eigen::Vector3d::Zero();
      dp[k] = h;
      Eigen::Vector2d a, b;
      cam.project(p + dp, &a);
      cam.project(p - dp, &b);
      Jn.col(k) = (a - b) / (2 * h);
    }
    const double rel = (J - Jn).norm() / Jn.norm();
    worst = std::max(worst, rel);
    EXPECT_LT(rel, 1e-6) << "point " << p.transpose() << "\nanalytic\n" << J << "\nnumeric\n" << Jn;
    // Normalized-plane Jacobian (2x2), only meaningful in front of the camera.
    const Eigen::Vector2d xy = p.head<2>() / p.z();
    Eigen::Matrix2d J2;
    cam.projectNormalized(xy, &J2);
    Eigen::Matrix2d J2n;
    for (int k = 0; k < 2; ++k) {
      Eigen::Vector2d d = Eigen::Vector2d::Zero();
      d[k] = h;
      J2n.col(k) = (cam.projectNormalized(xy + d) - cam.projectNormalized(xy - d)) / (2 * h);
    }
    EXPECT_LT((J2 - J2n).norm() / J2n.norm(), 1e-6);
  }
  std::printf("[ measured ] worst relative Jacobian error %.3g over %d points\n", worst, trials);
}

}  // namespace

TEST(CameraModel, FactoryPicksTheConfiguredModel) {
  EXPECT_NE(dynamic_cast<const PinholeRadtanCamera*>(makeCameraModel(eurocCam0()).get()), nullptr);
  EXPECT_NE(dynamic_cast<const EquidistantCamera*>(makeCameraModel(tumviFisheye()).get()), nullptr);
}

// lift then project back over the whole image within 1e-6 px.
void expectExactRoundTrip(const CameraModel& cam, const char* name) {
  int n = 0;
  const double worst = worstRoundTrip(cam, &n);
  std::printf("[ measured ] %s: worst round trip %.3g px over %d pixels\n", name, worst, n);
  EXPECT_LT(worst, 1e-6);
}

TEST(CameraModel, PinholeRadtanRoundTripOverTheWholeImage) {
  const auto cam = makeCameraModel(eurocCam0());
  expectExactRoundTrip(*cam, "pinhole-radtan");
  // The distortion is strong: the corner's undistorted point is far from its distorted one.
  Eigen::Vector3d xy1;
  ASSERT_TRUE(cam->liftNormalized(Eigen::Vector2d(0, 0), &xy1));
  const Eigen::Vector2d xd((0 - cam->calib().cx) / cam->calib().fx, (0 - cam->calib().cy) / cam->calib().fy);
  EXPECT_GT((xy1.head<2>() - xd).norm(), 0.1);
}

TEST(CameraModel, EquidistantRoundTripOverTheWholeImage) {
  const auto cam = makeCameraModel(tumviFisheye());
  expectExactRoundTrip(*cam, "equidistant");
  // Corners lie beyond 90 degrees: no normalized-plane point, but a valid ray.
  Eigen::Vector3d xy1;
  EXPECT_FALSE(cam->liftNormalized(Eigen::Vector2d(0, 0), &xy1));
  EXPECT_LT(cam->liftRay(Eigen::Vector2d(0, 0)).z(), 0.0);
}

TEST(CameraModel, PinholeRadtanJacobiansMatchNumericDifferentiation) {
  checkJacobians(*makeCameraModel(eurocCam0()), 500, 0.6);
}

TEST(CameraModel, EquidistantJacobiansMatchNumericDifferentiation) {
  checkJacobians(*makeCameraModel(tumviFisheye()), 500, 1.2);
}

TEST(CameraModel, RefusesPointsItCannotProject) {
  const auto cam = makeCameraModel(eurocCam0());
  Eigen::Vector2d uv;
  EXPECT_FALSE(cam->project(Eigen::Vector3d(0.1, 0.2, -1.0), &uv));
  EXPECT_FALSE(cam->project(Eigen::Vector3d(0.1, 0.2, 0.0), &uv));
  const auto fish = makeCameraModel(tumviFisheye());
  EXPECT_FALSE(fish->project(Eigen::Vector3d::Zero(), &uv));
  // The fisheye projects points slightly behind the image plane (wide field of view).
  EXPECT_TRUE(fish->project(Eigen::Vector3d(1.0, 0.0, -0.1), &uv));
}
