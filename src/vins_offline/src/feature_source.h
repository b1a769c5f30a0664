// --features DIR of the offline runner: externally tracked features and the IMU (vins_estimator/feature_csv.h),
// streamed in time order like the image sources.
#pragma once

#include <string>

#include "vins_core/dataset_source.h"
#include "vins_core/feature_csv.h"

namespace vins_offline {

class FeatureSource : public vins_core::Source {
 public:
  FeatureSource(const std::string& dir, const vins_core::InputSpec& spec, const vins_core::StereoCalib& calib)
      : dir_(dir), data_(vins_core::loadFeatureCsv(dir, calib, spec.pair_tolerance_ns)) {}

  std::string describe() const override {
    std::string s = "features " + dir_ + " (" + std::to_string(data_.frames.size()) + " frames, " +
                    std::to_string(data_.rows) + " observations, " + std::to_string(data_.imu.size()) + " IMU samples";
    if (data_.right_only) s += ", " + std::to_string(data_.right_only) + " right-only observations unused";
    if (data_.right_unpaired) s += ", " + std::to_string(data_.right_unpaired) + " right observations without a left frame";
    if (data_.not_liftable) s += ", " + std::to_string(data_.not_liftable) + " points not undistortable";
    if (data_.duplicates) s += ", " + std::to_string(data_.duplicates) + " duplicate rows";
    return s + ")";
  }

  void run(const vins_core::Sink& sink) override {
    // An IMU sample at a frame's stamp goes first (it belongs to the interval ending there).
    size_t i = 0;
    for (const auto& f : data_.frames) {
      for (; i < data_.imu.size() && data_.imu[i].t_ns <= f.stamp_ns; ++i)
        sink.imu(data_.imu[i].t_ns, data_.imu[i].acc, data_.imu[i].gyr);
      sink.features(f);
    }
    for (; i < data_.imu.size(); ++i) sink.imu(data_.imu[i].t_ns, data_.imu[i].acc, data_.imu[i].gyr);
  }

 private:
  std::string dir_;
  vins_core::FeatureCsvData data_;
};

}  // namespace vins_offline
