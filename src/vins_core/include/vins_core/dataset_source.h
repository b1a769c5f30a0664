// A recorded dataset streamed in time order to a sink (the offline runner's input): IMU samples and stereo pairs,
// images in mono8. Every source checks its input completely when constructed (DatasetError naming the file, topic
// or line), so that nothing runs on input that would fail later. AslSource here; BagSource (ROS) in
// vins_core/ros/bag_source.h.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "vins_core/asl_reader.h"
#include "vins_core/calibration.h"
#include "vins_core/feature_frame.h"

namespace vins_core {

struct InputSpec {
  std::string imu_topic, image0_topic, image1_topic;  // bag topics
  int64_t pair_tolerance_ns = 3'000'000;
  CameraCalib cam0, cam1;   // sizes the images must have
  std::string config_file;  // named in size errors
  int image_bit_depth = 16; // of mono16 images (feature_tracker.image_bit_depth)
};

// What a source hands to the pipeline, in time order.
struct Sink {
  std::function<void(int64_t t_ns, const Eigen::Vector3d& acc, const Eigen::Vector3d& gyr)> imu;
  std::function<void(int64_t t_ns, const cv::Mat& left, const cv::Mat& right)> stereo;
  // Externally tracked features (vins_offline --features): a frame that bypasses the front end.
  std::function<void(const FeatureFrame& frame)> features;
  std::function<void(const std::string& what, const std::string& reason)> skipped;  // a frame or sample dropped
};

class Source {
 public:
  virtual ~Source() = default;
  virtual std::string describe() const = 0;
  virtual void run(const Sink& sink) = 0;  // throws DatasetError on a read error mid-run
};

// Throws DatasetError "<where>: image is WxH but the configuration <file> says WxH" unless img has cam's size.
void checkImageSize(const cv::Mat& img, const CameraCalib& cam, const std::string& where, const InputSpec& spec);

// An ASL folder (loadAslSequence) that must hold imu0/data.csv and every listed image.
class AslSource : public Source {
 public:
  AslSource(const std::string& dir, const InputSpec& spec);
  std::string describe() const override;
  void run(const Sink& sink) override;

 private:
  InputSpec spec_;
  AslSequence seq_;
};

}  // namespace vins_core
