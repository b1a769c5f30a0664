// Reads an ASL (EuRoC) folder for ROS-free tools and tests: mav0/cam0, mav0/cam1 (data.csv + data/*.png) and
// mav0/imu0/data.csv. Stereo pairs are matched by timestamp; rows whose image file is missing are counted.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace feature_tracker {

class AslError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct AslStereoFrame {
  int64_t stamp_ns;
  std::string left_path, right_path;
};

struct AslImuSample {
  int64_t t_ns;
  Eigen::Vector3d gyro, acc;
};

struct AslSequence {
  std::string root;  // the folder holding cam0/, cam1/, imu0/
  std::vector<AslStereoFrame> frames;
  std::vector<AslImuSample> imu;  // empty when imu0/data.csv is absent
  int unpaired_rows = 0;          // cam rows without a partner within tolerance, or whose PNG is missing
};

// `dir` may be the dataset folder (containing mav0/) or mav0 itself. Throws AslError naming the file and line.
AslSequence loadAslSequence(const std::string& dir, int64_t pair_tolerance_ns = 3'000'000);

// Loads one image as 8-bit gray; throws AslError naming the file when it cannot be read.
cv::Mat loadGray(const std::string& path);

}  // namespace feature_tracker
