// The ROS shell around StereoTracker, shared by the nodelet and the plain node: stereo pairing by timestamp, image
// conversion and checks, IMU and bias input, publishing. All tracking work is StereoTracker's.
#pragma once

#include <cstdint>
#include <deque>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>

#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>

#include "feature_tracker/tracker.h"

namespace feature_tracker {

// Counters of what the shell skipped, logged on shutdown and readable by tests.
struct ShellCounters {
  int64_t pairs = 0;             // stereo pairs given to the tracker
  int64_t unpaired = 0;          // images dropped: no partner within the tolerance
  int64_t bad_images = 0;        // encoding or size refused, or the tracker threw ImageError
  int64_t out_of_order = 0;      // pairs not newer than the last one
  int64_t imu_rejected = 0;      // non-finite or not time-ordered IMU samples
};

class TrackerRos {
 public:
  // nh: topics; pnh: parameters (`config_file` required, `timing_csv` optional path). Throws ConfigError or
  // std::runtime_error with the reason when it cannot start.
  TrackerRos(ros::NodeHandle nh, ros::NodeHandle pnh);
  ~TrackerRos();

  const ShellCounters& counters() const { return counters_; }

 private:
  void imageCallback(const sensor_msgs::ImageConstPtr& msg, int stream);
  void imuCallback(const sensor_msgs::ImuConstPtr& msg);
  void biasCallback(const sensor_msgs::ImuConstPtr& msg);
  void pairAndTrack();
  void processPair(const sensor_msgs::ImageConstPtr& left, const sensor_msgs::ImageConstPtr& right);
  // mono8 view of the message (converted from rgb8/bgr8/rgba8/bgra8/mono16); empty Mat and a reason if refused.
  cv::Mat toMono(const sensor_msgs::ImageConstPtr& msg, std::string* reason) const;
  void refuse(int stream, const std::string& reason);
  void publishTiming(const ros::Time& stamp, const FrontendTiming& t);

  std::mutex mutex_;
  TrackerConfig cfg_;
  std::unique_ptr<StereoTracker> tracker_;
  std::string topics_[2];
  ros::Subscriber sub_img_[2], sub_imu_, sub_bias_;
  ros::Publisher pub_feature_, pub_img_, pub_timing_;
  std::deque<sensor_msgs::ImageConstPtr> queue_[2];
  int64_t tolerance_ns_ = 3'000'000;
  int64_t last_pair_ns_ = -1, last_imu_ns_ = -1, last_imu_wall_ns_ = -1;
  bool warned_no_imu_ = false;
  std::set<std::string> logged_;  // (stream + reason) already logged once
  std::ofstream timing_csv_;
  ShellCounters counters_;
};

}  // namespace feature_tracker
