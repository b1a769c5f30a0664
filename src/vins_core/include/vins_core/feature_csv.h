// Externally tracked features as an input of the estimator (vins_offline --features DIR): a user's own front end,
// or converted AprilGrid detections (vins-tools april2features). Layout of DIR:
//   features.csv   `#timestamp_ns,camera,id,u,v`, one row per observation: camera 0 (left) or 1 (right), a track id
//                  that is stable over time and shared by the left and right observation of one point, (u, v) in
//                  distorted pixels of that camera; rows in any order.
//   imu0/data.csv  ASL/EuRoC IMU `timestamp_ns,w_x,w_y,w_z,a_x,a_y,a_z` [rad/s, m/s^2].
// Points are undistorted with the configuration's camera models into the FeatureFrame of the front end (the same
// contract as /feature_tracker/feature): left-anchored, a right observation only where the left one exists.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "vins_core/asl_reader.h"  // DatasetError, loadAslImu
#include "vins_core/calibration.h"
#include "vins_core/feature_frame.h"
#include "vins_core/imu_types.h"

namespace vins_core {

struct FeatureCsvData {
  std::vector<FeatureFrame> frames;  // left-camera stamps in time order
  std::vector<ImuSample> imu;                          // time order
  long rows = 0;               // observations read
  long right_only = 0;         // right observations without a left one of the same id and frame (not used)
  long right_unpaired = 0;     // right rows whose stamp matches no left frame within the tolerance (not used)
  long not_liftable = 0;       // pixels the camera model cannot undistort (dropped)
  long duplicates = 0;         // second observation of one id in one frame and camera (dropped)
};

// Reads and checks DIR completely; throws DatasetError naming the file and line of the first problem.
FeatureCsvData loadFeatureCsv(const std::string& dir, const StereoCalib& calib, int64_t pair_tolerance_ns = 3'000'000);

}  // namespace vins_core
