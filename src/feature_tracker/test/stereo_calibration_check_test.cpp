// StereoCalibrationCheck: median and rejected share against hand-counted statistics, a warning only at the end of
// a window whose median is past the bound, none for good figures, a high rejected share alone, or too few matches.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "feature_tracker/stereo_calibration_check.h"

namespace feature_tracker {
namespace {

TrackingStats frame(double px, int accepted, int rejected) {
  TrackingStats s;
  s.epipolar_px.assign(accepted, px);
  s.stereo_epipolar_rejected = rejected;
  return s;
}

TEST(StereoCalibrationCheck, GoodCalibrationNeverWarns) {
  StereoCalibrationCheck c;
  for (int k = 0; k < 3 * StereoCalibrationCheck::kWindowFrames; ++k)
    EXPECT_EQ(c.add(frame(k % 2 ? 0.104 : 0.204, 100, 3)), "");
  EXPECT_EQ(c.matches(), 3 * StereoCalibrationCheck::kWindowFrames * 100);
  EXPECT_NEAR(c.medianPx(), 0.105, 1e-9);  // half the matches in [0.10, 0.11) px: that bin's centre
  EXPECT_NEAR(c.rejectedShare(), 3.0 / 103.0, 1e-12);
  EXPECT_EQ(c.warnings(), 0);
}

TEST(StereoCalibrationCheck, OffCalibrationWarnsOncePerWindowWithTheFigures) {
  StereoCalibrationCheck c;
  int warnings = 0;
  std::string last;
  for (int k = 0; k < 2 * StereoCalibrationCheck::kWindowFrames; ++k) {
    const std::string w = c.add(frame(1.234, 60, 40));  // 1.23 px median, 40 % rejected
    if (!w.empty()) {
      ++warnings;
      last = w;
      EXPECT_EQ((k + 1) % StereoCalibrationCheck::kWindowFrames, 0) << "only at the end of a window";
    }
  }
  EXPECT_EQ(warnings, 2);
  EXPECT_EQ(c.warnings(), 2);
  EXPECT_NEAR(c.medianPx(), 1.235, 1e-9);
  char median[32];
  std::snprintf(median, sizeof(median), "%.2f px", c.medianPx());
  EXPECT_NE(last.find(median), std::string::npos) << last;
  EXPECT_NE(last.find("40 %"), std::string::npos) << last;
}

TEST(StereoCalibrationCheck, OnlyTheMedianDecides) {
  StereoCalibrationCheck off, mismatched;
  std::string a, b;
  for (int k = 0; k < StereoCalibrationCheck::kWindowFrames; ++k) {
    a = off.add(frame(0.8, 100, 0));           // no rejections, but the accepted matches sit 0.8 px off
    b = mismatched.add(frame(0.1, 70, 30));    // 30 % rejected (blank or repeated texture), median 0.1 px
  }
  EXPECT_FALSE(a.empty());
  EXPECT_TRUE(b.empty()) << b;
  EXPECT_NEAR(mismatched.rejectedShare(), 0.3, 1e-12);  // still reported
}

TEST(StereoCalibrationCheck, TooFewMatchesGiveNoVerdict) {
  StereoCalibrationCheck c;
  std::string w;
  for (int k = 0; k < StereoCalibrationCheck::kWindowFrames; ++k) w = c.add(frame(3.0, k < 2 ? 100 : 0, 0));
  EXPECT_EQ(w, "");  // 200 accepted matches in the window: below kMinMatches
  EXPECT_NEAR(c.medianPx(), 1.505, 1e-9);  // beyond 1.5 px: the overflow bin
}

}  // namespace
}  // namespace feature_tracker
