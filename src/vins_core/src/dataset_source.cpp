#include "vins_core/dataset_source.h"

#include <algorithm>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

namespace vins_core {

void checkImageSize(const cv::Mat& img, const CameraCalib& cam, const std::string& where, const InputSpec& spec) {
  if (img.cols == cam.width && img.rows == cam.height) return;
  std::ostringstream os;
  os << where << ": image is " << img.cols << "x" << img.rows << " but the configuration " << spec.config_file
     << " says " << cam.width << "x" << cam.height;
  throw DatasetError(os.str());
}

AslSource::AslSource(const std::string& dir, const InputSpec& spec)
    : spec_(spec), seq_(loadAslSequence(dir, spec.pair_tolerance_ns)) {
  const std::string where = "ASL folder " + seq_.root;
  if (!seq_.has_imu_csv) throw DatasetError("ASL folder: " + seq_.imu_csv + " is missing");
  if (seq_.imu.empty()) throw DatasetError(seq_.imu_csv + " holds no IMU samples");
  if (!seq_.missing_images.empty())
    throw DatasetError("ASL folder: image file " + seq_.missing_images.front() + " is missing");
  if (seq_.frames.empty()) throw DatasetError(where + ": no cam0/cam1 images share a stamp");
  // IMU only around the images (EuRoC excerpts ship the whole sequence's IMU): from 1 s before the first pair to
  // 0.1 s after the last, as vins-tools euroc2bag clips it, so that bag and folder runs see the same samples.
  const int64_t lo = seq_.frames.front().stamp_ns - 1'000'000'000LL, hi = seq_.frames.back().stamp_ns + 100'000'000LL;
  auto& imu = seq_.imu;
  imu.erase(std::remove_if(imu.begin(), imu.end(), [&](const ImuSample& s) { return s.t_ns < lo || s.t_ns > hi; }),
            imu.end());
  if (imu.empty()) throw DatasetError(where + ": imu0/data.csv has no sample near the images");
  // Size check on the first pair, before anything runs.
  const AslStereoFrame& first = seq_.frames.front();
  checkImageSize(cv::imread(first.left_path, cv::IMREAD_GRAYSCALE), spec.cam0, first.left_path, spec);
  checkImageSize(cv::imread(first.right_path, cv::IMREAD_GRAYSCALE), spec.cam1, first.right_path, spec);
}

std::string AslSource::describe() const {
  return "ASL folder " + seq_.root + " (" + std::to_string(seq_.frames.size()) + " stereo pairs, " +
         std::to_string(seq_.imu.size()) + " IMU samples)";
}

void AslSource::run(const Sink& sink) {
  // Merge by stamp; an IMU sample at the same stamp as a pair goes first (it belongs to the interval ending there).
  size_t i = 0;
  const auto& imu = seq_.imu;
  for (const AslStereoFrame& p : seq_.frames) {
    for (; i < imu.size() && imu[i].t_ns <= p.stamp_ns; ++i) sink.imu(imu[i].t_ns, imu[i].acc, imu[i].gyr);
    const cv::Mat left = cv::imread(p.left_path, cv::IMREAD_GRAYSCALE);
    const cv::Mat right = cv::imread(p.right_path, cv::IMREAD_GRAYSCALE);
    if (left.size() != cv::Size(spec_.cam0.width, spec_.cam0.height) ||
        right.size() != cv::Size(spec_.cam1.width, spec_.cam1.height)) {
      sink.skipped(p.left_path, "unreadable image or size differs from the configuration");
      continue;
    }
    sink.stereo(p.stamp_ns, left, right);
  }
  for (; i < imu.size(); ++i) sink.imu(imu[i].t_ns, imu[i].acc, imu[i].gyr);
}

}  // namespace vins_core
