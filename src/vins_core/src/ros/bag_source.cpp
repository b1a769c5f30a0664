#include "vins_core/ros/bag_source.h"

#include <cstdlib>
#include <deque>
#include <filesystem>
#include <map>
#include <utility>

#include <rosbag/view.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>

#include "vins_core/ros/image_msg.h"

namespace vins_core {

namespace {
// mono8 copy of an image message (empty with the reason when it cannot be converted): the copy outlives the message.
cv::Mat ownedMono8(const sensor_msgs::Image& msg, std::string* reason, int bit_depth) {
  cv::Mat m = imageToMono8(msg, reason, bit_depth);
  return !m.empty() && m.data == msg.data.data() ? m.clone() : m;
}
}  // namespace

BagSource::BagSource(const std::string& path, const InputSpec& spec) : path_(path), spec_(spec) {
  if (!std::filesystem::is_regular_file(path)) throw DatasetError("bag " + path + " does not exist");
  try {
    bag_.open(path, rosbag::bagmode::Read);
  } catch (const rosbag::BagException& e) {
    throw DatasetError("bag " + path + " is corrupt or not a ROS bag: " + e.what());
  }
  try {
    checkTopics();
    checkFirstImages();
  } catch (const rosbag::BagException& e) {
    throw DatasetError("bag " + path + " cannot be read (corrupt?): " + e.what());
  } catch (const ros::Exception& e) {
    throw DatasetError("bag " + path + " cannot be read (corrupt?): " + e.what());
  }
}

void BagSource::checkTopics() {
  rosbag::View all(bag_);
  if (all.size() == 0) throw DatasetError("bag " + path_ + " is empty (no messages)");
  std::map<std::string, std::pair<std::string, size_t>> present;  // topic -> (type, count)
  for (const rosbag::ConnectionInfo* c : all.getConnections()) present[c->topic].first = c->datatype;
  for (auto& [topic, tc] : present) tc.second = rosbag::View(bag_, rosbag::TopicQuery(topic)).size();
  std::string listing;
  for (const auto& [topic, tc] : present)
    listing += "\n  " + topic + " (" + tc.first + ", " + std::to_string(tc.second) + " messages)";
  const std::vector<std::pair<std::string, std::string>> want = {
      {spec_.image0_topic, "sensor_msgs/Image"}, {spec_.image1_topic, "sensor_msgs/Image"},
      {spec_.imu_topic, "sensor_msgs/Imu"}};
  std::string missing;
  for (const auto& [topic, type] : want) {
    auto it = present.find(topic);
    if (it == present.end() || it->second.second == 0)
      missing += "\n  " + topic + " (" + type + ")";
    else if (it->second.first != type)
      throw DatasetError("bag " + path_ + ": topic " + topic + " holds " + it->second.first + ", expected " + type);
  }
  if (!missing.empty())
    throw DatasetError("bag " + path_ + " has no messages on the configured topic(s):" + missing + "\nit holds:" +
                       listing + "\n(topics come from " + spec_.config_file + ")");
  counts_ = {present[spec_.image0_topic].second, present[spec_.image1_topic].second, present[spec_.imu_topic].second};
}

void BagSource::checkFirstImages() {
  for (int s = 0; s < 2; ++s) {
    const std::string& topic = s == 0 ? spec_.image0_topic : spec_.image1_topic;
    rosbag::View v(bag_, rosbag::TopicQuery(topic));
    sensor_msgs::ImageConstPtr img = v.begin()->instantiate<sensor_msgs::Image>();
    std::string reason;
    const cv::Mat m = img ? imageToMono8(*img, &reason, spec_.image_bit_depth) : cv::Mat();
    if (m.empty()) throw DatasetError("bag " + path_ + " topic " + topic + ": " + reason);
    checkImageSize(m, s == 0 ? spec_.cam0 : spec_.cam1, "bag " + path_ + " topic " + topic, spec_);
  }
}

std::string BagSource::describe() const {
  return "bag " + path_ + " (" + std::to_string(counts_[0]) + " + " + std::to_string(counts_[1]) + " images, " +
         std::to_string(counts_[2]) + " IMU samples)";
}

void BagSource::run(const Sink& sink) {
  // Bag order, as rosbag play would publish it; left and right paired by header stamp like the tracker nodelet.
  std::deque<std::pair<int64_t, cv::Mat>> q[2];
  const std::string topics[2] = {spec_.image0_topic, spec_.image1_topic};
  try {
    rosbag::View view(bag_, rosbag::TopicQuery({spec_.image0_topic, spec_.image1_topic, spec_.imu_topic}));
    for (const rosbag::MessageInstance& m : view) {
      if (m.getTopic() == spec_.imu_topic) {
        sensor_msgs::ImuConstPtr imu = m.instantiate<sensor_msgs::Imu>();
        if (!imu) continue;
        sink.imu(static_cast<int64_t>(imu->header.stamp.toNSec()),
                 Eigen::Vector3d(imu->linear_acceleration.x, imu->linear_acceleration.y, imu->linear_acceleration.z),
                 Eigen::Vector3d(imu->angular_velocity.x, imu->angular_velocity.y, imu->angular_velocity.z));
        continue;
      }
      const int s = m.getTopic() == spec_.image0_topic ? 0 : 1;
      sensor_msgs::ImageConstPtr img = m.instantiate<sensor_msgs::Image>();
      if (!img) continue;
      std::string reason;
      cv::Mat mono = ownedMono8(*img, &reason, spec_.image_bit_depth);
      const auto& cam = s == 0 ? spec_.cam0 : spec_.cam1;
      if (mono.empty() || mono.cols != cam.width || mono.rows != cam.height) {
        sink.skipped(topics[s], mono.empty() ? reason : "image size differs from the configuration");
        continue;
      }
      q[s].emplace_back(static_cast<int64_t>(img->header.stamp.toNSec()), mono);
      while (!q[0].empty() && !q[1].empty()) {
        const int64_t tl = q[0].front().first, tr = q[1].front().first;
        if (std::llabs(tl - tr) <= spec_.pair_tolerance_ns) {
          sink.stereo(tl, q[0].front().second, q[1].front().second);
          q[0].pop_front();
          q[1].pop_front();
        } else {
          const int drop = tl < tr ? 0 : 1;
          sink.skipped(topics[drop], "no partner image within the stereo tolerance");
          q[drop].pop_front();
        }
      }
    }
  } catch (const rosbag::BagException& e) {
    throw DatasetError("bag " + path_ + " became unreadable mid-run (corrupt chunk?): " + e.what());
  } catch (const ros::Exception& e) {
    throw DatasetError("bag " + path_ + " became unreadable mid-run (corrupt chunk?): " + e.what());
  }
}

}  // namespace vins_core
