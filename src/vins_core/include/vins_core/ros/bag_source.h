// A ROS 1 bag as a dataset source (dataset_source.h), read with the rosbag C++ API (no roscore): the configured
// image0/image1/imu topics, checked when opened (topics present with the right types and messages, first image of
// each camera decodable and of the configured size), then streamed in bag order with left and right paired by
// header stamp like the tracker nodelet.
#pragma once

#include <string>
#include <vector>

#include <rosbag/bag.h>

#include "vins_core/dataset_source.h"

namespace vins_core {

class BagSource : public Source {
 public:
  BagSource(const std::string& path, const InputSpec& spec);  // throws DatasetError
  std::string describe() const override;
  void run(const Sink& sink) override;

 private:
  void checkTopics();
  void checkFirstImages();

  std::string path_;
  InputSpec spec_;
  rosbag::Bag bag_;
  std::vector<size_t> counts_;  // image0, image1, imu messages
};

}  // namespace vins_core
