#include "tracker_ros.h"

#include <cmath>
#include <vector>

#include <cv_bridge/cv_bridge.h>
#include <opencv2/imgproc.hpp>
#include <sensor_msgs/PointCloud.h>
#include <sensor_msgs/image_encodings.h>
#include <std_msgs/Float64MultiArray.h>

#include "vins_core/ros/feature_msg.h"
#include "vins_core/ros/image_msg.h"
#include "feature_tracker/memory_policy.h"
#include "feature_tracker/opencv_threads.h"

namespace feature_tracker {

namespace enc = sensor_msgs::image_encodings;

// Field order of the /feature_tracker/timing message; the same names as timing_frontend.csv after stamp_ns.
// data[0] = stamp seconds, data[1] = stamp nanoseconds (exact stamps in float64), then these fields.
// Longest hold of a stereo pair waiting for the IMU past its stamp or the previous pair's bias (frame_gate.h).
static constexpr double kGateMaxWaitS = 0.1;

static const char* kTimingLabel =
    "stamp_sec,stamp_nsec,prediction_ms,tracking_ms,stereo_ms,detection_ms,ransac_ms,total_ms,detected,"
    "num_features,num_stereo";

TrackerRos::TrackerRos(ros::NodeHandle nh, ros::NodeHandle pnh) {
  std::string config_file;
  if (!pnh.getParam("config_file", config_file) || config_file.empty())
    throw std::runtime_error("parameter " + pnh.resolveName("config_file") + " is not set (path of the YAML)");
  cfg_ = TrackerConfig::load(config_file);  // throws vins_core::ConfigError naming file and key
  bool use_pred = cfg_.use_imu_prediction;
  if (pnh.getParam("use_imu_prediction", use_pred)) cfg_.use_imu_prediction = use_pred;  // ROS overrides YAML
  setOpenCvThreads(cfg_.opencv_threads);  // process-wide, as the memory policy below
  tracker_ = std::make_unique<StereoTracker>(cfg_);
  // Per-frame OpenCV temporaries recycled, not page-faulted in again (memory_policy.h); the whole process is affected.
  const bool retained = retainFreedMemory();
  pairer_ = std::make_unique<StereoPairer<sensor_msgs::ImageConstPtr>>(
      static_cast<int64_t>(std::llround(cfg_.stereo_sync_tolerance_ms * 1e6)));
  imu_gate_ = std::make_unique<ImuGate>(tracker_->imuMaxGapNs());
  gate_ = std::make_unique<FrameGate<ImagePair>>(kGateMaxWaitS, cfg_.use_imu_prediction,
                                                 static_cast<size_t>(cfg_.max_queued_pairs));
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
  sub_td_ = nh.subscribe("/vins_estimator/td", 10, &TrackerRos::timeOffsetCallback, this);
  gate_timer_ = nh.createWallTimer(ros::WallDuration(0.02), [this](const ros::WallTimerEvent&) {
    std::lock_guard<std::mutex> lock(mutex_);
    drainGate();
  });
  ROS_INFO("feature_tracker: config %s, images %s + %s (pairing tolerance %.1f ms), IMU %s, prediction %s, freed "
           "memory %s",
           config_file.c_str(), topics_[0].c_str(), topics_[1].c_str(), cfg_.stereo_sync_tolerance_ms,
           cfg_.imu_topic.c_str(), cfg_.use_imu_prediction ? "on" : "off",
           retained ? "kept in the process" : "returned to the kernel (mallopt unavailable)");
}

ShellCounters TrackerRos::counters() const {
  ShellCounters c;
  c.pairs = pairs_;
  c.unpaired = pairer_->unpaired();
  c.out_of_order = pairer_->outOfOrder();
  c.bad_images = refusals_.count();
  c.imu_rejected = imu_gate_->nonFinite() + imu_gate_->outOfOrder() + tracker_->droppedImuSamples();
  c.imu_gaps = imu_gate_->gaps();
  c.no_prediction = imu_watch_.framesWithoutPrediction();
  c.late = gate_->timeouts();
  c.overflow = gate_->overflows();
  return c;
}

TrackerRos::~TrackerRos() { logSummary(); }

void TrackerRos::logSummary() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (summary_logged_) return;
  summary_logged_ = true;
  const ShellCounters c = counters();
  ROS_INFO("feature_tracker: %lld stereo pairs tracked (%lld without prediction); skipped %lld unpaired images, "
           "%lld bad images, %lld out-of-order images, %lld IMU samples; %lld IMU gaps; %lld pairs tracked late "
           "(IMU or bias held them %.0f ms); %lld pairs dropped for a full queue (max_queued_pairs %d)",
           static_cast<long long>(c.pairs), static_cast<long long>(c.no_prediction),
           static_cast<long long>(c.unpaired), static_cast<long long>(c.bad_images),
           static_cast<long long>(c.out_of_order), static_cast<long long>(c.imu_rejected),
           static_cast<long long>(c.imu_gaps), static_cast<long long>(c.late), 1e3 * kGateMaxWaitS,
           static_cast<long long>(c.overflow), cfg_.max_queued_pairs);
}

void TrackerRos::imuCallback(const sensor_msgs::ImuConstPtr& msg) {
  std::lock_guard<std::mutex> lock(mutex_);
  const int64_t t = static_cast<int64_t>(msg->header.stamp.toNSec());
  const Eigen::Vector3d w(msg->angular_velocity.x, msg->angular_velocity.y, msg->angular_velocity.z);
  const ImuGate::Verdict v = imu_gate_->check(t, w);
  if (v != ImuGate::Verdict::kAccepted) {
    // The first of each kind in full, then a throttled line: a broken driver must not flood the log.
    bool& first = v == ImuGate::Verdict::kAcceptedAfterGap ? logged_imu_gap_ : logged_imu_skip_;
    const std::string line = imu_gate_->describe(v, cfg_.imu_topic);
    if (!first) ROS_WARN("feature_tracker: %s", line.c_str());
    else ROS_WARN_THROTTLE(10.0, "feature_tracker: %s", line.c_str());
    first = true;
  }
  if (v == ImuGate::Verdict::kClockJumpBack) {
    const size_t dropped = gate_->onClockJump(t, static_cast<int64_t>(vins_core::kStampBackToleranceS * 1e9));
    if (dropped > 0) ROS_WARN("feature_tracker: dropped %zu held pairs of the old timeline", dropped);
  }
  if (imu_gate_->accepted(v)) {
    tracker_->addImu(t, w);
    gate_->onImu(t - tracker_->timeOffsetNs());  // on the camera clock: a pair waits for IMU past stamp + td
    drainGate();
  }
}

void TrackerRos::biasCallback(const sensor_msgs::ImuConstPtr& msg) {
  // /vins_estimator/bias: angular_velocity = gyro bias b_g, linear_acceleration = accelerometer bias b_a.
  std::lock_guard<std::mutex> lock(mutex_);
  tracker_->setGyroBias(Eigen::Vector3d(msg->angular_velocity.x, msg->angular_velocity.y, msg->angular_velocity.z));
  gate_->onBias(static_cast<int64_t>(msg->header.stamp.toNSec()));
  drainGate();
}

void TrackerRos::timeOffsetCallback(const std_msgs::Float64ConstPtr& msg) {
  // /vins_estimator/td: camera stamp + td = IMU time [s].
  std::lock_guard<std::mutex> lock(mutex_);
  if (std::isfinite(msg->data)) tracker_->setTimeOffset(msg->data);
}

void TrackerRos::drainGate() {
  int64_t stamp;
  ImagePair pair;
  bool late;
  while (gate_->next(ros::WallTime::now().toSec(), &stamp, &pair, &late)) {
    if (late)
      ROS_WARN_THROTTLE(5.0, "feature_tracker: stereo pair at %.3f s waited %.0f ms for %s or /vins_estimator/bias; "
                        "tracked anyway (%lld so far)", 1e-9 * stamp, 1e3 * kGateMaxWaitS, cfg_.imu_topic.c_str(),
                        static_cast<long long>(gate_->timeouts()));
    processPair(pair.first, pair.second);
  }
}

void TrackerRos::refuse(int stream, const std::string& reason) {
  const std::string line = refusals_.refuse(topics_[stream], reason);
  if (!line.empty())
    ROS_WARN("feature_tracker: %s", line.c_str());
  else
    ROS_WARN_THROTTLE(10.0, "feature_tracker: %s: %lld bad frames skipped so far (all streams: %lld)",
                      topics_[stream].c_str(), static_cast<long long>(refusals_.count(topics_[stream])),
                      static_cast<long long>(refusals_.count()));
}

void TrackerRos::imageCallback(const sensor_msgs::ImageConstPtr& msg, int stream) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> notes;
  const auto pairs =
      pairer_->push(stream, static_cast<int64_t>(msg->header.stamp.toNSec()), msg, topics_, &notes);
  for (const std::string& n : notes) {
    if (!logged_unpaired_) ROS_WARN("feature_tracker: %s", n.c_str());
    else ROS_WARN_THROTTLE(5.0, "feature_tracker: %s", n.c_str());
    logged_unpaired_ = true;
  }
  for (const auto& p : pairs) {
    int64_t dropped = 0;
    if (!gate_->push(p.stamp_ns, ImagePair(p.left, p.right), ros::WallTime::now().toSec(), &dropped))
      ROS_WARN_THROTTLE(5.0, "feature_tracker: %zu stereo pairs waiting (max_queued_pairs): dropped the oldest, at "
                        "%.3f s (%lld dropped so far)", gate_->held(), 1e-9 * dropped,
                        static_cast<long long>(gate_->overflows()));
  }
  drainGate();
}

void TrackerRos::processPair(const sensor_msgs::ImageConstPtr& left_msg, const sensor_msgs::ImageConstPtr& right_msg) {
  const int64_t stamp = static_cast<int64_t>(left_msg->header.stamp.toNSec());
  std::string reason;
  // Views of the message buffers for mono8 (the messages outlive the call), converted copies otherwise.
  const cv::Mat left = vins_core::imageToMono8(*left_msg, &reason, cfg_.image_bit_depth);
  if (left.empty()) return refuse(0, reason);
  const cv::Mat right = vins_core::imageToMono8(*right_msg, &reason, cfg_.image_bit_depth);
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

  vins_core::FeatureFrame frame;
  const int jumps = tracker_->clockJumps();
  try {
    frame = tracker_->track(stamp, left, right);
  } catch (const ImageError& e) {
    return refuse(0, e.what());
  }
  if (tracker_->clockJumps() != jumps) ROS_WARN("feature_tracker: %s", tracker_->lastClockJump().c_str());
  const std::string calib = calib_check_.add(tracker_->lastStats());
  if (!calib.empty()) ROS_WARN("feature_tracker: %s", calib.c_str());
  ++pairs_;
  gate_->onTracked(stamp);
  if (cfg_.use_imu_prediction && tracker_->lastStats().prev_features > 0) {
    // Without IMU the tracker uses the previous positions as KLT guess; say so once.
    const std::string w = imu_watch_.onFrame(stamp, tracker_->lastStats().prediction_used, imu_gate_->lastStampNs(),
                                             cfg_.imu_topic);
    if (!w.empty()) ROS_WARN("feature_tracker: %s", w.c_str());
  }

  sensor_msgs::PointCloudPtr out = boost::make_shared<sensor_msgs::PointCloud>(vins_core::encode(frame));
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

void TrackerRos::publishTiming(const ros::Time& stamp, const vins_core::FrontendTiming& t) {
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
