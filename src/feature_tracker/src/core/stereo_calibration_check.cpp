#include "feature_tracker/stereo_calibration_check.h"

#include <algorithm>
#include <cstdio>

namespace feature_tracker {

void StereoCalibrationCheck::Tally::add(const TrackingStats& s) {
  for (double d : s.epipolar_px) {
    const int b = std::min(static_cast<int>(bins.size()) - 1, static_cast<int>(std::max(0.0, d) / kBinPx));
    ++bins[b];
  }
  accepted += static_cast<int64_t>(s.epipolar_px.size());
  rejected += s.stereo_epipolar_rejected;
}

double StereoCalibrationCheck::Tally::medianPx() const {
  if (accepted == 0) return 0.0;
  int64_t below = 0;
  for (size_t b = 0; b < bins.size(); ++b) {
    below += bins[b];
    if (2 * below >= accepted) return (static_cast<double>(b) + 0.5) * kBinPx;  // bin centre
  }
  return static_cast<double>(bins.size()) * kBinPx;
}

double StereoCalibrationCheck::Tally::rejectedShare() const {
  const int64_t all = accepted + rejected;
  return all > 0 ? static_cast<double>(rejected) / static_cast<double>(all) : 0.0;
}

std::string StereoCalibrationCheck::add(const TrackingStats& s) {
  run_.add(s);
  window_.add(s);
  if (++window_frames_ < kWindowFrames) return "";
  std::string warning;
  const double median = window_.medianPx(), share = window_.rejectedShare();
  if (window_.accepted >= kMinMatches && median > kWarnMedianPx) {
    char buf[400];
    std::snprintf(buf, sizeof(buf),
                  "stereo calibration looks off: over the last %d frames the stereo matches lie %.2f px (median) "
                  "from the config's epipolar lines (a good calibration: under %.1f px; real EuRoC 0.14 px) and "
                  "%.0f %% fail the epipolar check; check cam1's body_T_cam against cam0's and both intrinsics",
                  window_frames_, median, kWarnMedianPx, 100.0 * share);
    warning = buf;
    ++warnings_;
  }
  window_ = Tally();
  window_frames_ = 0;
  return warning;
}

}  // namespace feature_tracker
