// The ROS shell around StereoTracker, shared by the nodelet and the plain node: stereo pairing by timestamp, image
// conversion and checks, IMU and bias input, publishing. All tracking work is StereoTracker's.
#pragma once

#include <cstdint>
#include <fstream>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <std_msgs/Float64.h>

#include "feature_tracker/frame_gate.h"
#include "feature_tracker/input_guard.h"
#include "feature_tracker/stereo_calibration_check.h"
#include "feature_tracker/tracker.h"

namespace feature_tracker {

// Counters of what the shell skipped, logged on shutdown and readable by tests.
struct ShellCounters {
  int64_t pairs = 0;             // stereo pairs given to the tracker
  int64_t unpaired = 0;          // images dropped: no partner within the tolerance
  int64_t bad_images = 0;        // encoding or size refused, or the tracker threw ImageError
  int64_t out_of_order = 0;      // images not newer than the previous one of their stream
  int64_t imu_rejected = 0;      // non-finite or not time-ordered IMU samples
  int64_t imu_gaps = 0;          // holes longer than the predictor's max gap
  int64_t no_prediction = 0;     // pairs tracked without prediction although it is on
  int64_t late = 0;              // pairs released by the FrameGate after waiting max_wait for IMU or bias
  int64_t overflow = 0;          // pairs dropped by the FrameGate for a full queue (oldest first)
};

class TrackerRos {
 public:
  // nh: topics; pnh: parameters (`config_file` required, `timing_csv` optional path). Throws ConfigError or
  // std::runtime_error with the reason when it cannot start.
  TrackerRos(ros::NodeHandle nh, ros::NodeHandle pnh);
  ~TrackerRos();

  ShellCounters counters() const;
  // Logs the counters (pairs tracked, what was skipped); also done by the destructor, which may run after
  // ros::shutdown() when rosconsole no longer prints, so the plain node calls it before shutting down.
  void logSummary();

 private:
  void imageCallback(const sensor_msgs::ImageConstPtr& msg, int stream);
  void imuCallback(const sensor_msgs::ImuConstPtr& msg);
  void biasCallback(const sensor_msgs::ImuConstPtr& msg);
  void timeOffsetCallback(const std_msgs::Float64ConstPtr& msg);
  void processPair(const sensor_msgs::ImageConstPtr& left, const sensor_msgs::ImageConstPtr& right);
  void drainGate();  // tracks the pairs the gate releases (mutex_ held)
  void refuse(int stream, const std::string& reason);
  void publishTiming(const ros::Time& stamp, const vins_core::FrontendTiming& t);

  std::mutex mutex_;
  TrackerConfig cfg_;
  std::unique_ptr<StereoTracker> tracker_;
  std::string topics_[2];
  ros::Subscriber sub_img_[2], sub_imu_, sub_bias_, sub_td_;
  ros::Publisher pub_feature_, pub_img_, pub_timing_;
  // The bad-input decisions (input_guard.h); the shell only logs what they report.
  std::unique_ptr<StereoPairer<sensor_msgs::ImageConstPtr>> pairer_;
  std::unique_ptr<ImuGate> imu_gate_;
  using ImagePair = std::pair<sensor_msgs::ImageConstPtr, sensor_msgs::ImageConstPtr>;
  std::unique_ptr<FrameGate<ImagePair>> gate_;
  ros::WallTimer gate_timer_;  // releases held pairs when IMU or bias stall
  ImuWatch imu_watch_;
  StereoCalibrationCheck calib_check_;  // warns when the stereo matches disagree with the calibration
  RefusalLog refusals_;
  bool logged_unpaired_ = false, logged_imu_skip_ = false, logged_imu_gap_ = false;
  std::ofstream timing_csv_;
  int64_t pairs_ = 0;
  bool summary_logged_ = false;
};

}  // namespace feature_tracker
