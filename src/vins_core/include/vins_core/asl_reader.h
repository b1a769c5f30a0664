// Reads an ASL (EuRoC) folder: mav0/cam0, mav0/cam1 (data.csv + data/*.png), mav0/imu0/data.csv. The one reader of
// the offline runner (through AslSource, dataset_source.h), ft_bench and the tests. Stereo pairs are matched by
// stamp within a tolerance, each right row used once; rows without a partner and pairs with a missing PNG are
// counted (and the missing files listed).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "vins_core/imu_types.h"

namespace vins_core {

// A dataset (ASL folder or bag) that cannot be used; what() names the file, line or topic.
class DatasetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct AslStereoFrame {
  int64_t stamp_ns;
  std::string left_path, right_path;
};

struct AslSequence {
  std::string root;                    // the folder holding cam0/, cam1/, imu0/
  std::vector<AslStereoFrame> frames;  // in stamp order
  std::string imu_csv;                 // root/imu0/data.csv
  bool has_imu_csv = false;            // false: imu stays empty
  std::vector<ImuSample> imu;          // in stamp order (stable: equal stamps keep the file's order)
  std::vector<std::string> missing_images;  // image files of stamp-matched pairs that do not exist (pair left out)
  int unpaired_rows = 0;  // camera rows in no frame: no partner within tolerance, or a pair with a missing image
};

// `dir` may be the dataset folder (containing mav0/) or mav0 itself. Throws DatasetError naming the file and line.
AslSequence loadAslSequence(const std::string& dir, int64_t pair_tolerance_ns = 3'000'000);

// The comma-separated cells of one csv line, blanks around each cell removed.
std::vector<std::string> splitCsv(const std::string& line);

// An ASL imu0/data.csv (`timestamp_ns,wx,wy,wz,ax,ay,az`, gyro first as in EuRoC) in stamp order; throws
// DatasetError naming the file and line.
std::vector<ImuSample> loadAslImu(const std::string& csv);

// Loads one image as 8-bit grey; throws DatasetError naming the file when it cannot be read.
cv::Mat loadGray(const std::string& path);

}  // namespace vins_core
