// The ROS shell around the Estimator, shared by the nodelet and the plain node (DESIGN.md "Threads"): callbacks
// only buffer (MeasurementBuffer) and drive the IMU-rate ImuPropagator; one processing thread solves and publishes.
// Writes the run outputs of docs/architecture.md through RunOutputs, like the offline runner.
#pragma once

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/PointCloud.h>
#include <std_msgs/Float64.h>
#include <std_msgs/Float64MultiArray.h>
#include <tf/transform_broadcaster.h>

#include "vins_estimator/estimator.h"
#include "vins_estimator/measurement_buffer.h"
#include "vins_estimator/propagator.h"
#include "vins_estimator/run_outputs.h"

namespace vins_estimator {

class EstimatorRos {
 public:
  // pnh parameters: `config_file` (required), `output_dir` (overrides the YAML's output_path; "" = YAML).
  // runner: "nodelet" or "node" (summary.json). Throws with the reason when it cannot start.
  EstimatorRos(ros::NodeHandle nh, ros::NodeHandle pnh, const std::string& runner);
  ~EstimatorRos();

 private:
  void imuCallback(const sensor_msgs::ImuConstPtr& msg);
  void featureCallback(const sensor_msgs::PointCloudConstPtr& msg);
  void frontendTimingCallback(const std_msgs::Float64MultiArrayConstPtr& msg);
  void processLoop();
  void publishUpdate(const std_msgs::Header& header, EstimatorStatus st);
  void writeSummary();
  void logFaultEvents(const std::vector<EstimatorEvent>& events);  // ROS_WARN + events.jsonl (out_mutex_ held)

  std::string config_file_;  // declared before cfg_: the initializer list reads the parameter into it first
  EstimatorConfig cfg_;
  std::string output_dir_, runner_, frame_world_ = "world", frame_body_ = "body";
  std::unique_ptr<Estimator> estimator_;  // touched by the processing thread only
  MeasurementBuffer buffer_;              // thread-safe

  std::mutex prop_mutex_;  // propagator: IMU callback and processing thread
  ImuPropagator propagator_;
  std::mutex out_mutex_;   // RunOutputs and summary: all threads
  std::unique_ptr<RunOutputs> out_;
  RunSummary summary_;
  std::chrono::steady_clock::time_point wall0_;
  double cpu0_ = 0;
  int64_t last_imu_ns_ = INT64_MIN;
  int64_t bad_feature_msgs_ = 0;

  ros::Subscriber sub_imu_, sub_feature_, sub_fe_timing_;
  ros::Publisher pub_imu_prop_, pub_odom_, pub_path_, pub_cloud_, pub_extrinsic_, pub_bias_, pub_timing_, pub_td_;
  Eigen::Vector3d bias_g_ = Eigen::Vector3d::Zero(), bias_a_ = Eigen::Vector3d::Zero();  // last tracked biases
  tf::TransformBroadcaster tf_;
  static constexpr size_t kPathKeep = 8192;  // /vins_estimator/path shows 8192..16383 poses (7-14 min at 20 Hz)
  nav_msgs::Path path_;

  std::atomic<bool> running_{true};
  std::thread worker_;
};

}  // namespace vins_estimator
