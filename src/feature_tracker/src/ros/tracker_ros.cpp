#include "tracker_ros.h"

#include <cmath>

#include <cv_bridge/cv_bridge.h>
#include <opencv2/imgproc.hpp>
#include <sensor_msgs/PointCloud.h>
#include <sensor_msgs/image_encodings.h>
#include <std_msgs/Float64MultiArray.h>

#include "feature_tracker/feature_msg.h"

namespace feature_tracker {

namespace enc = sensor_msgs::image_encodings;

// Field order of the /feature_tracker/timing message; the same names as timing_frontend.csv after stamp_ns.
// data[0] = stamp seconds, data[1] = stamp nanoseconds (exact stamps in float64), then these fields.
static const char* kTimingLabel =
    "stamp_sec,stamp_nsec,prediction_ms,tracking_ms,stereo_ms,detection_ms,ransac_ms,total_ms,detected,"
    "num_features,num_stereo";

TrackerRos::TrackerRos(ros::NodeHandle nh, ros::NodeHandle pnh) {
  std::string config_file;
  if (!pnh.getParam("config_file", config_file) || config_file.empty())
    throw std::runtime_error("parameter " + pnh.resolveName("config_file") + " is not set (path of the YAML)");
  cfg_ = TrackerConfig::load(config_file);  // throws ConfigError naming file and key
  bool use_pred = cfg_.use_imu_prediction;
  if (pnh.getParam("use_imu_prediction", use_pred)) cfg_.use_imu_prediction = use_pred;  // ROS overrides YAML
  tracker_ = std::make_unique<StereoTracker>(cfg_);
  tolerance_ns_ = static_cast<int64_t>(std::llround(cfg_.stereo_sync_tolerance_ms * 1e6));
  topics_[0] = cfg_.image0_topic;
  topics_[1] = cfg_.image1_topic;

  std::string timing_csv;
  if (pnh.getParam("timing_csv", timing_csv) && !timing_csv.empty()) {
    timing_csv_.open(timing_csv);
    if (!timing_csv_) throw std::runtime_error("cannot write timing_csv " + timing_csv);
    timing_csv_ << "stamp_ns,prediction_ms,tracking_ms,stereo_ms,detection_ms,ransac_ms,total_ms,detected,"
                   "num_features,num_stereo\n";
  }

  pub_feature_ = nh.advertise<sensor_msgs::PointCloud>("/feature_tracker/feature", 100);
  pub_img_ = nh.advertise<sensor_msgs::Image>("/feature_tracker/feature_img", 2);
  pub_timing_ = nh.advertise<std_msgs::Float64MultiArray>("/feature_tracker/timing", 100);
  // Queues deep enough for a bag played faster than real time: frames are paired, not dropped, by the shell.
  sub_img_[0] = nh.subscribe<sensor_msgs::Image>(topics_[0], 50,
                                                 [this](const sensor_msgs::ImageConstPtr& m) { imageCallback(m, 0); });
  sub_img_[1] = nh.subscribe<sensor_msgs::Image>(topics_[1], 50,
                                                 [this](const sensor_msgs::ImageConstPtr& m) { imageCallback(m, 1); });
  sub_imu_ = nh.subscribe(cfg_.imu_topic, 2000, &TrackerRos::imuCallback, this, ros::TransportHints().tcpNoDelay());
  sub_bias_ = nh.subscribe("/vins_estimator/bias", 10, &TrackerRos::biasCallback, this);
  ROS_INFO("feature_tracker: config %s, images %s + %s (pairing tolerance %.1f ms), IMU %s, prediction %s",
           config_file.c_str(), topics_[0].c_str(), topics_[1].c_str(), cfg_.stereo_sync_tolerance_ms,
           cfg_.imu_topic.c_str(), cfg_.use_imu_prediction ? "on" : "off");
}

TrackerRos::~TrackerRos() {
  ROS_INFO("feature_tracker: %lld stereo pairs tracked; skipped %lld unpaired images, %lld bad images, %lld "
           "out-of-order pairs, %lld IMU samples",
           static_cast<long long>(counters_.pairs), static_cast<long long>(counters_.unpaired),
           static_cast<long long>(counters_.bad_images), static_cast<long long>(counters_.out_of_order),
           static_cast<long long>(counters_.imu_rejected + tracker_->droppedImuSamples()));
}

void TrackerRos::imuCallback(const sensor_msgs::ImuConstPtr& msg) {
  std::lock_guard<std::mutex> lock(mutex_);
  const int64_t t = static_cast<int64_t>(msg->header.stamp.toNSec());
  const Eigen::Vector3d w(msg->angular_velocity.x, msg->angular_velocity.y, msg->angular_velocity.z);
  if (!w.allFinite() || t <= last_imu_ns_) {
    ++counters_.imu_rejected;
    ROS_WARN_THROTTLE(5.0, "feature_tracker: %s: skipped %lld IMU samples (non-finite or not after the previous one)",
                      cfg_.imu_topic.c_str(), static_cast<long long>(counters_.imu_rejected));
    return;
  }
  last_imu_ns_ = t;
  last_imu_wall_ns_ = static_cast<int64_t>(ros::WallTime::now().toNSec());
  tracker_->addImu(t, w);
}

void TrackerRos::biasCallback(const sensor_msgs::ImuConstPtr& msg) {
  // /vins_estimator/bias: angular_velocity = gyro bias b_g, linear_acceleration = accelerometer bias b_a.
  std::lock_guard<std::mutex> lock(mutex_);
  tracker_->setGyroBias(Eigen::Vector3d(msg->angular_velocity.x, msg->angular_velocity.y, msg->angular_velocity.z));
}

void TrackerRos::refuse(int stream, const std::string& reason) {
  ++counters_.bad_images;
  // One line per stream and reason, then a throttled count, so a wrong stream does not flood the log.
  if (logged_.insert(topics_[stream] + reason).second) {
    ROS_WARN("feature_tracker: %s: frame skipped: %s", topics_[stream].c_str(), reason.c_str());
  } else {
    ROS_WARN_THROTTLE(10.0, "feature_tracker: %s: %lld bad frames skipped so far", topics_[stream].c_str(),
                      static_cast<long long>(counters_.bad_images));
  }
}

cv::Mat TrackerRos::toMono(const sensor_msgs::ImageConstPtr& msg, std::string* reason) const {
  try {
    const std::string& e = msg->encoding;
    if (e == enc::MONO8 || e == enc::TYPE_8UC1) return cv_bridge::toCvShare(msg, e)->image;
    if (e == enc::RGB8 || e == enc::BGR8 || e == enc::RGBA8 || e == enc::BGRA8)
      return cv_bridge::toCvShare(msg, enc::MONO8)->image;  // cv_bridge converts colour to grey
    if (e == enc::MONO16 || e == enc::TYPE_16UC1) {
      cv::Mat out;
      cv_bridge::toCvShare(msg, e)->image.convertTo(out, CV_8U, 1.0 / 256.0);  // keep the top 8 bits
      return out;
    }
    *reason = "unsupported encoding '" + e + "' (use mono8, mono16, rgb8, bgr8, rgba8 or bgra8)";
  } catch (const cv_bridge::Exception& ex) {
    *reason = std::string("cannot convert the image: ") + ex.what();
  }
  return cv::Mat();
}

void TrackerRos::imageCallback(const sensor_msgs::ImageConstPtr& msg, int stream) {
  std::lock_guard<std::mutex> lock(mutex_);
  queue_[stream].push_back(msg);
  pairAndTrack();
}

void TrackerRos::pairAndTrack() {
  // Stamps of each stream increase, so a front image older than the other front by more than the tolerance can
  // never be paired: drop it and count it.
  while (!queue_[0].empty() && !queue_[1].empty()) {
    const int64_t tl = static_cast<int64_t>(queue_[0].front()->header.stamp.toNSec());
    const int64_t tr = static_cast<int64_t>(queue_[1].front()->header.stamp.toNSec());
    if (std::llabs(tl - tr) <= tolerance_ns_) {
      auto left = queue_[0].front(), right = queue_[1].front();
      queue_[0].pop_front();
      queue_[1].pop_front();
      processPair(left, right);
      continue;
    }
    const int drop = tl < tr ? 0 : 1;
    ++counters_.unpaired;
    ROS_WARN("feature_tracker: %s: image at %.6f s has no partner on %s within %.1f ms; skipped (%lld so far)",
             topics_[drop].c_str(), queue_[drop].front()->header.stamp.toSec(), topics_[1 - drop].c_str(),
             cfg_.stereo_sync_tolerance_ms, static_cast<long long>(counters_.unpaired));
    queue_[drop].pop_front();
  }
  // A stream that stopped must not make the other one grow without bound.
  for (int s = 0; s < 2; ++s) {
    while (queue_[s].size() > 30) {
      ++counters_.unpaired;
      ROS_WARN_THROTTLE(5.0, "feature_tracker: %s: no images on %s; dropping unpaired frames (%lld so far)",
                        topics_[s].c_str(), topics_[1 - s].c_str(), static_cast<long long>(counters_.unpaired));
      queue_[s].pop_front();
    }
  }
}

void TrackerRos::processPair(const sensor_msgs::ImageConstPtr& left_msg, const sensor_msgs::ImageConstPtr& right_msg) {
  const int64_t stamp = static_cast<int64_t>(left_msg->header.stamp.toNSec());
  if (stamp <= last_pair_ns_) {
    ++counters_.out_of_order;
    ROS_WARN("feature_tracker: %s: stereo pair at %.6f s is not after the previous one; skipped",
             topics_[0].c_str(), left_msg->header.stamp.toSec());
    return;
  }
  std::string reason;
  const cv::Mat left = toMono(left_msg, &reason);
  if (left.empty()) return refuse(0, reason);
  const cv::Mat right = toMono(right_msg, &reason);
  if (right.empty()) return refuse(1, reason);
  try {
    tracker_->checkImage(left, topics_[0], cfg_.calib.cam0);
  } catch (const ImageError& e) {
    return refuse(0, e.what());
  }
  try {
    tracker_->checkImage(right, topics_[1], cfg_.calib.cam1);
  } catch (const ImageError& e) {
    return refuse(1, e.what());
  }
  if (cfg_.use_imu_prediction && !warned_no_imu_) {
    const int64_t wall = static_cast<int64_t>(ros::WallTime::now().toNSec());
    if (last_imu_wall_ns_ < 0 || wall - last_imu_wall_ns_ > 500'000'000) {
      warned_no_imu_ = true;  // warned once: the tracker falls back to the previous positions as KLT guess
      ROS_WARN("feature_tracker: no IMU samples on %s: tracking without the eq. 1-5 prediction",
               cfg_.imu_topic.c_str());
    }
  }

  FeatureFrame frame;
  try {
    frame = tracker_->track(stamp, left, right);
  } catch (const ImageError& e) {
    return refuse(0, e.what());
  }
  last_pair_ns_ = stamp;
  ++counters_.pairs;

  sensor_msgs::PointCloudPtr out = boost::make_shared<sensor_msgs::PointCloud>(encode(frame));
  out->header.stamp = left_msg->header.stamp;
  pub_feature_.publish(out);  // shared pointer: zero-copy to the estimator nodelet in the same manager
  publishTiming(left_msg->header.stamp, tracker_->lastTiming());

  if (cfg_.publish_debug_image && pub_img_.getNumSubscribers() > 0) {
    const cv::Mat dbg = tracker_->drawDebug();
    if (!dbg.empty()) {
      cv_bridge::CvImage img(left_msg->header, dbg.channels() == 3 ? enc::BGR8 : enc::MONO8, dbg);
      pub_img_.publish(img.toImageMsg());
    }
  }
}

void TrackerRos::publishTiming(const ros::Time& stamp, const FrontendTiming& t) {
  if (timing_csv_.is_open()) {
    timing_csv_ << stamp.toNSec() << ',' << t.prediction_ms << ',' << t.tracking_ms << ',' << t.stereo_ms << ','
                << t.detection_ms << ',' << t.ransac_ms << ',' << t.total_ms << ',' << (t.detected ? 1 : 0) << ','
                << t.num_features << ',' << t.num_stereo << '\n';
  }
  if (pub_timing_.getNumSubscribers() == 0) return;
  std_msgs::Float64MultiArrayPtr m = boost::make_shared<std_msgs::Float64MultiArray>();
  m->layout.dim.resize(1);
  m->layout.dim[0].label = kTimingLabel;
  m->layout.dim[0].size = 11;
  m->layout.dim[0].stride = 11;
  m->data = {static_cast<double>(stamp.sec), static_cast<double>(stamp.nsec), t.prediction_ms, t.tracking_ms,
             t.stereo_ms, t.detection_ms, t.ransac_ms, t.total_ms, t.detected ? 1.0 : 0.0,
             static_cast<double>(t.num_features), static_cast<double>(t.num_stereo)};
  pub_timing_.publish(m);
}

}  // namespace feature_tracker
