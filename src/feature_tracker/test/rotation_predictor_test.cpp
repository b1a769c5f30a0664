// IMU rotation prediction (eqs. 1-5): pure synthetic rotations between two frames, predicted feature positions
// against the true projections, and the effect of the prediction on pyramidal KLT for a large rotation.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include <opencv2/imgproc.hpp>

#include "vins_core/camera_model.h"
#include "feature_tracker/klt_tracker.h"
#include "feature_tracker/rotation_predictor.h"
#include "feature_tracker/tracker_config.h"
#include "test_util.h"

using namespace feature_tracker;
using ft_test::eurocConfig;

namespace {

Eigen::Matrix3d expSO3(const Eigen::Vector3d& phi) {
  const double a = phi.norm();
  return a < 1e-15 ? Eigen::Matrix3d::Identity() : Eigen::AngleAxisd(a, phi / a).toRotationMatrix();
}

// Pixel grid of the image, away from the border.
std::vector<cv::Point2f> pixelGrid(const vins_core::CameraCalib& c, int step) {
  std::vector<cv::Point2f> pts;
  for (int v = 20; v < c.height - 20; v += step)
    for (int u = 20; u < c.width - 20; u += step) pts.emplace_back(static_cast<float>(u), static_cast<float>(v));
  return pts;
}

// Worst distance between eq. 5's prediction and the true position of rays rotated by R_ck1_ck_true.
double worstPredictionError(const vins_core::CameraModel& cam, const Eigen::Matrix3d& R_pred, const Eigen::Matrix3d& R_true,
                            int* n_compared) {
  double worst = 0;
  *n_compared = 0;
  const std::vector<cv::Point2f> pts = pixelGrid(cam.calib(), 16);
  const std::vector<cv::Point2f> pred = RotationPredictor::predict(cam, R_pred, pts);
  for (size_t i = 0; i < pts.size(); ++i) {
    Eigen::Vector2d truth;
    // Rotation only: any depth gives the same pixel (eq. 5 ignores translation, as the synthetic motion has none).
    const Eigen::Vector3d p = 3.7 * cam.liftRay(Eigen::Vector2d(pts[i].x, pts[i].y));
    if (!cam.project(R_true * p, &truth) || !cam.inImage(truth)) continue;
    worst = std::max(worst, (Eigen::Vector2d(pred[i].x, pred[i].y) - truth).norm());
    ++*n_compared;
  }
  return worst;
}

}  // namespace

TEST(RotationPredictor, ConstantRateWithBiasPredictsWithinOnePixel) {
  const TrackerConfig& cfg = eurocConfig();
  const auto cam = vins_core::makeCameraModel(cfg.calib.cam0);
  const Eigen::Matrix3d R_b_c = cfg.calib.cam0.R_b_c();
  RotationPredictor pred(R_b_c);
  const Eigen::Vector3d w_true(0.4, -0.9, 1.3);  // rad/s in the body frame (a fast turn: ~4.7 deg per frame)
  const Eigen::Vector3d b_g(0.01, -0.02, 0.03);
  // 200 Hz gyro with an offset so that no sample falls on a frame stamp.
  const int64_t t0 = 1'000'002'300, t1 = t0 + 50'000'000;
  for (int64_t t = 990'000'000; t < 1'060'000'000; t += 5'000'000) pred.addGyro(t, w_true + b_g);
  pred.setGyroBias(b_g);
  Eigen::Matrix3d R_bk_bk1;
  ASSERT_TRUE(pred.integrate(t0, t1, &R_bk_bk1));
  const Eigen::Matrix3d R_bk_bk1_true = expSO3(w_true * 0.05);
  EXPECT_LT((R_bk_bk1 - R_bk_bk1_true).norm(), 1e-9);
  // Eq. 4: the camera rotation maps rays of C_k into C_{k+1}.
  const Eigen::Matrix3d R_ck1_ck_true = (R_b_c.transpose() * R_bk_bk1_true * R_b_c).transpose();
  const Eigen::Matrix3d R_ck1_ck = pred.cameraRotation(R_bk_bk1);
  int n = 0;
  const double worst = worstPredictionError(*cam, R_ck1_ck, R_ck1_ck_true, &n);
  std::printf("[ measured ] eq. 5 worst prediction error %.3g px over %d features (rotation %.2f deg)\n", worst, n,
              w_true.norm() * 0.05 * 180 / M_PI);
  EXPECT_GT(n, 500);
  EXPECT_LT(worst, 1.0);
  // Without the bias correction the prediction misses by more than a pixel: the bias input is used.
  pred.setGyroBias(Eigen::Vector3d::Zero());
  ASSERT_TRUE(pred.integrate(t0, t1, &R_bk_bk1));
  EXPECT_GT(worstPredictionError(*cam, pred.cameraRotation(R_bk_bk1), R_ck1_ck_true, &n), 1.0);
}

TEST(RotationPredictor, VaryingRateAt200HzPredictsWithinOnePixel) {
  const TrackerConfig& cfg = eurocConfig();
  const auto cam = vins_core::makeCameraModel(cfg.calib.cam0);
  RotationPredictor pred(cfg.calib.cam0.R_b_c());
  auto w = [](double t) { return Eigen::Vector3d(1.5 * std::sin(7 * t), 0.8 * std::cos(5 * t), -1.0 + 2 * t); };
  for (int64_t t = 0; t <= 200'000'000; t += 5'000'000) pred.addGyro(t, w(1e-9 * t));
  // Truth: 1 us steps of the exact rate.
  const int64_t t0 = 40'000'000, t1 = 90'000'000;
  Eigen::Matrix3d R_true = Eigen::Matrix3d::Identity();
  for (int64_t t = t0; t < t1; t += 1000) R_true = R_true * expSO3(w(1e-9 * (t + 500)) * 1e-6);
  Eigen::Matrix3d R;
  ASSERT_TRUE(pred.integrate(t0, t1, &R));
  int n = 0;
  const double worst = worstPredictionError(*cam, pred.cameraRotation(R), pred.cameraRotation(R_true), &n);
  std::printf("[ measured ] varying rate: worst prediction error %.3g px over %d features\n", worst, n);
  EXPECT_LT(worst, 1.0);
}

TEST(RotationPredictor, RefusesGapsAndDropsOutOfOrderSamples) {
  RotationPredictor pred(Eigen::Matrix3d::Identity());
  pred.addGyro(0, Eigen::Vector3d(0, 0, 1));
  pred.addGyro(5'000'000, Eigen::Vector3d(0, 0, 1));
  pred.addGyro(4'000'000, Eigen::Vector3d(0, 0, 1));  // out of order
  pred.addGyro(5'000'000, Eigen::Vector3d(0, 0, 1));  // duplicate
  pred.addGyro(6'000'000, Eigen::Vector3d(0, NAN, 1));  // not finite
  EXPECT_EQ(pred.droppedSamples(), 3);
  pred.addGyro(200'000'000, Eigen::Vector3d(0, 0, 1));  // 195 ms hole
  Eigen::Matrix3d R;
  EXPECT_TRUE(pred.integrate(0, 5'000'000, &R));
  EXPECT_NEAR(Eigen::AngleAxisd(R).angle(), 0.005, 1e-12);
  EXPECT_FALSE(pred.integrate(0, 150'000'000, &R));  // across the hole
  EXPECT_TRUE(R.isIdentity());
  EXPECT_FALSE(pred.integrate(-10'000'000, 5'000'000, &R));  // starts before the first sample
  EXPECT_FALSE(pred.integrate(300'000'000, 350'000'000, &R));  // after the last sample
}

// Large pure rotation between two rendered images: the eq. 5 initial guess lets KLT converge where the previous
// position does not. Images are rendered from one textured "sky" (rays -> texture) with the pinhole model.
TEST(RotationPredictor, PredictionCutsKltFailuresOnALargeRotation) {
  const vins_core::CameraCalib c = ft_test::pinhole752x480(460);
  const auto cam = vins_core::makeCameraModel(c);
  // Texture on a sphere parameterised by azimuth/elevation: smoothed noise at 0.1 deg resolution.
  cv::Mat tex(1800, 3600, CV_8UC1);
  cv::RNG rng(7);
  rng.fill(tex, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(tex, tex, cv::Size(0, 0), 2.0);
  cv::normalize(tex, tex, 0, 255, cv::NORM_MINMAX);
  auto render = [&](const Eigen::Matrix3d& R_w_c) {
    cv::Mat mapx(c.height, c.width, CV_32F), mapy(c.height, c.width, CV_32F);
    for (int v = 0; v < c.height; ++v)
      for (int u = 0; u < c.width; ++u) {
        const Eigen::Vector3d d = R_w_c * cam->liftRay(Eigen::Vector2d(u, v));
        mapx.at<float>(v, u) = static_cast<float>((std::atan2(d.x(), d.z()) + M_PI) * 1800.0 / M_PI);
        mapy.at<float>(v, u) = static_cast<float>((std::asin(d.y()) + M_PI / 2) * 1800.0 / M_PI);
      }
    cv::Mat img;
    cv::remap(tex, img, mapx, mapy, cv::INTER_LINEAR, cv::BORDER_WRAP);
    return img;
  };
  const Eigen::Matrix3d R_w_c0 = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d R_c0_c1 = expSO3(Eigen::Vector3d(0.03, 0.14, 0.05));  // 8.6 deg: ~70 px image motion
  const cv::Mat img0 = render(R_w_c0), img1 = render(R_w_c0 * R_c0_c1);
  std::vector<cv::Point2f> pts;
  cv::goodFeaturesToTrack(img0, pts, 200, 0.01, 25);
  ASSERT_GT(pts.size(), 150u);
  KltOptions opt;
  const Pyramid p0 = buildPyramid(img0, opt), p1 = buildPyramid(img1, opt);
  const Eigen::Matrix3d R_c1_c0 = R_c0_c1.transpose();
  const std::vector<cv::Point2f> predicted = RotationPredictor::predict(*cam, R_c1_c0, pts);
  struct Result {
    int failed = 0, compared = 0;
    double guess_err = 0, track_err = 0;
  };
  auto run = [&](const std::vector<cv::Point2f>& guess) {
    Result r;
    std::vector<cv::Point2f> out;
    const auto st = trackKlt(p0, p1, pts, guess, &out, opt);
    for (size_t i = 0; i < pts.size(); ++i) {
      Eigen::Vector2d truth;
      const bool visible = cam->project(R_c1_c0 * cam->liftRay(Eigen::Vector2d(pts[i].x, pts[i].y)), &truth) &&
                           cam->inImage(truth, 12);
      if (!visible) continue;
      ++r.compared;
      r.guess_err += (Eigen::Vector2d(guess[i].x, guess[i].y) - truth).norm();
      if (st[i] != KltResult::kOk || (Eigen::Vector2d(out[i].x, out[i].y) - truth).norm() > 1.0) ++r.failed;
    }
    r.guess_err /= std::max(1, r.compared);
    return r;
  };
  const Result with = run(predicted), without = run(pts);
  std::printf("[ measured ] KLT failure rate: %.3f with prediction, %.3f without (%d features); mean initial-guess "
              "error %.3f px with, %.2f px without\n",
              double(with.failed) / with.compared, double(without.failed) / without.compared, with.compared,
              with.guess_err, without.guess_err);
  EXPECT_LT(with.guess_err, 1.0);
  EXPECT_GT(without.guess_err, 30.0);
  EXPECT_LT(with.failed * 4, without.failed);  // at least 4x fewer failures
  EXPECT_LT(double(with.failed) / with.compared, 0.05);
}
