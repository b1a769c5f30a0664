// Running check of the stereo calibration the front end was given: how far its stereo matches lie from the
// config's epipolar lines (eq. 13) and how many the eq. 14 check rejects. A good calibration keeps the accepted
// matches' median well under a pixel (real EuRoC with its own calibration: 0.13-0.14 px, 3 % of raw matches past
// 1.5 px); cam1 0.2 deg off in cam0 puts it at 1.2 px with 39 % past 1.5 px, and the estimator then sees stereo
// depths that disagree with the IMU (a rendered MH_01 ran away by 40 m). The check says so, with the figures, once
// per window of frames while it lasts, so the user looks at the calibration before at the estimator. Only the
// median decides: the rejected share is reported, but mismatches on blank or repeated texture move it as much as
// the calibration does (realistic renders with a good calibration: up to 24 % in a window at a 0.10 px median; cam1
// 0.25 deg off: 4 % at 0.72 px).
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "feature_tracker/tracker.h"

namespace feature_tracker {

class StereoCalibrationCheck {
 public:
  static constexpr double kWarnMedianPx = 0.5;        // accepted matches' median epipolar distance
  static constexpr int kWindowFrames = 200;           // 10 s at 20 Hz
  static constexpr int kMinMatches = 500;             // per window, for a verdict

  // Adds one frame's stereo statistics; returns a warning at the end of a window whose median is past
  // kWarnMedianPx, else an empty string.
  std::string add(const TrackingStats& s);

  // Over the whole run so far.
  int64_t matches() const { return run_.accepted; }
  double medianPx() const { return run_.medianPx(); }
  double rejectedShare() const { return run_.rejectedShare(); }
  int64_t warnings() const { return warnings_; }

 private:
  struct Tally {
    static constexpr double kBinPx = 0.01;
    std::array<int64_t, 151> bins{};  // [0, 1.5) px in 0.01 px bins; the last bin holds anything beyond
    int64_t accepted = 0, rejected = 0;
    void add(const TrackingStats& s);
    double medianPx() const;
    double rejectedShare() const;
  };
  Tally run_, window_;
  int window_frames_ = 0;
  int64_t warnings_ = 0;
};

}  // namespace feature_tracker
