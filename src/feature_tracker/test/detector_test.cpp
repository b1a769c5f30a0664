// Shi-Tomasi detection (paper 2.1): the bounding-box shortcut finds the corners of a whole-image
// cv::goodFeaturesToTrack, and detection on pyramid level 1 finds true corners in full-resolution pixels.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

#include "feature_tracker/detector.h"
#include "feature_tracker/klt_tracker.h"

using namespace feature_tracker;

namespace {

// White 20 px squares on a grey background every 60 px: corners at known places.
cv::Mat squares(std::vector<cv::Point2f>* corners) {
  cv::Mat img(480, 752, CV_8UC1, cv::Scalar(60));
  for (int y = 30; y + 20 < img.rows; y += 60)
    for (int x = 30; x + 20 < img.cols; x += 60) {
      cv::rectangle(img, cv::Rect(x, y, 20, 20), cv::Scalar(200), cv::FILLED);
      for (int dy : {0, 20})
        for (int dx : {0, 20}) corners->emplace_back(x + dx - 0.5f, y + dy - 0.5f);
    }
  cv::GaussianBlur(img, img, cv::Size(5, 5), 1.0);
  return img;
}

double nearest(const cv::Point2f& p, const std::vector<cv::Point2f>& set) {
  double best = 1e9;
  for (const auto& q : set) best = std::min(best, static_cast<double>(std::hypot(p.x - q.x, p.y - q.y)));
  return best;
}

}  // namespace

TEST(Detector, BoundingBoxShortcutMatchesTheWholeImage) {
  // Textured image with tracks everywhere except the lower right: the free box is a part of the image.
  cv::Mat img(480, 752, CV_8UC1);
  cv::randu(img, 0, 255);
  cv::GaussianBlur(img, img, cv::Size(7, 7), 2.0);
  std::vector<cv::Point2f> existing;
  for (int y = 10; y < 480; y += 30)
    for (int x = 10; x < 752; x += 30)
      if (x < 450 || y < 250) existing.emplace_back(x, y);
  DetectorOptions opt;
  opt.max_cnt = static_cast<int>(existing.size()) + 40;
  const std::vector<cv::Point2f> got = detectNewFeatures(img, existing, opt);

  cv::Mat mask(img.size(), CV_8UC1, cv::Scalar(255));
  for (const auto& p : existing) cv::circle(mask, p, opt.min_dist, cv::Scalar(0), cv::FILLED);
  std::vector<cv::Point2f> want;
  cv::goodFeaturesToTrack(img, want, 40, opt.quality_level, opt.min_dist, mask);
  ASSERT_GE(want.size(), 20u);
  ASSERT_EQ(got.size(), want.size());
  int same = 0;
  for (const auto& p : got) same += nearest(p, want) < 1e-3 ? 1 : 0;
  std::printf("[ measured ] %d of %zu corners identical to the whole-image call\n", same, want.size());
  EXPECT_GE(same, static_cast<int>(0.95 * want.size()));
}

TEST(Detector, LevelOneFindsTrueCornersAwayFromExistingTracks) {
  std::vector<cv::Point2f> truth;
  const cv::Mat img = squares(&truth);
  KltOptions klt;
  klt.levels = 3;
  const Pyramid pyr = buildPyramid(img, klt);  // [image, derivatives] per level
  const std::vector<cv::Point2f> existing = {{100, 100}, {400, 240}, {700, 420}};
  DetectorOptions opt;
  opt.max_cnt = 150;
  opt.min_dist = 25;
  opt.level = 1;
  const std::vector<cv::Point2f> raw = detectNewFeatures(pyr[2], existing, opt);
  const std::vector<cv::Point2f> got = detectNewFeatures(pyr[2], existing, opt, cv::Mat(), img);  // refined
  ASSERT_GE(got.size(), 60u);
  ASSERT_EQ(raw.size(), got.size());
  double worst_raw = 0;
  for (const auto& p : raw) worst_raw = std::max(worst_raw, nearest(p, truth));
  double worst = 0;
  for (const auto& p : got) {
    worst = std::max(worst, nearest(p, truth));
    EXPECT_GE(nearest(p, existing), opt.min_dist - 4.0) << p;  // rounding at half resolution + refinement
    EXPECT_TRUE(p.x >= 0 && p.y >= 0 && p.x < img.cols && p.y < img.rows) << p;
  }
  std::printf("[ measured ] %zu corners on level 1, worst distance to a true corner %.2f px unrefined, %.2f px "
              "after cornerSubPix (full resolution)\n",
              got.size(), worst_raw, worst);
  EXPECT_LE(worst_raw, 4.0);
  EXPECT_LE(worst, 1.0);
}
