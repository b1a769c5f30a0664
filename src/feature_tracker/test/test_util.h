// Shared helpers of the front-end gtests: the repository's EuRoC configuration, the shared data folder and the
// CI rule for missing data.
#pragma once

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdlib>
#include <string>

#include "feature_tracker/tracker_config.h"

namespace ft_test {

// A 752x480 pinhole camera without distortion, principal point at the centre, focal length f.
inline vins_core::CameraCalib pinhole752x480(double f) {
  vins_core::CameraCalib c;
  c.width = 752;
  c.height = 480;
  c.fx = c.fy = f;
  c.cx = 376;
  c.cy = 240;
  return c;
}

// config/euroc/euroc_stereo_imu.yaml, loaded once.
inline const feature_tracker::TrackerConfig& eurocConfig() {
  static const feature_tracker::TrackerConfig c =
      feature_tracker::TrackerConfig::load(std::string(VINS_SOURCE_DIR) + "/config/euroc/euroc_stereo_imu.yaml");
  return c;
}

inline std::string sharedDataDir() {
  const char* env = std::getenv("VINS_SHARED_DATA");
  return (env && *env) ? std::string(env) : std::string(VINS_SOURCE_DIR) + "/../shared/data";
}

inline bool fileExists(const std::string& p) {
  struct stat s;
  return ::stat(p.c_str(), &s) == 0;
}

inline bool inCi() {
  const char* ci = std::getenv("CI");
  return ci && std::string(ci) == "true";
}

}  // namespace ft_test

// Missing data: FAIL in CI (CI=true), skip elsewhere.
#define FT_REQUIRE_FILE(path)                                                          \
  do {                                                                                 \
    if (!ft_test::fileExists(path)) {                                                  \
      if (ft_test::inCi()) FAIL() << "required data missing (CI=true): " << (path);    \
      GTEST_SKIP() << "data missing: " << (path) << " (set VINS_SHARED_DATA)";         \
    }                                                                                  \
  } while (0)
