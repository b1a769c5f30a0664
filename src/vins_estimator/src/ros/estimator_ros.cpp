#include "estimator_ros.h"

#include <geometry_msgs/PoseArray.h>
#include <nav_msgs/Odometry.h>

#include "vins_core/ros/feature_msg.h"
#include "vins_core/stamp_jump.h"

namespace vins_estimator {

namespace {

EstimatorConfig loadConfig(const ros::NodeHandle& pnh, std::string* config_file) {
  if (!pnh.getParam("config_file", *config_file) || config_file->empty())
    throw std::runtime_error("parameter " + pnh.resolveName("config_file") + " is not set (path of the YAML)");
  return EstimatorConfig::load(*config_file);  // throws vins_core::ConfigError naming file and key
}

geometry_msgs::Pose toPose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  geometry_msgs::Pose m;
  m.position.x = p.x();
  m.position.y = p.y();
  m.position.z = p.z();
  m.orientation.x = q.x();
  m.orientation.y = q.y();
  m.orientation.z = q.z();
  m.orientation.w = q.w();
  return m;
}

// pose.covariance: row-major 6x6 over [x y z rotX rotY rotZ], position in the world frame and the rotation about
// the world (header frame) axes, R_est = Exp(rot) R_true (pose_covariance.h). twist.covariance: the linear block
// in the child (body) frame like the twist, R^T Sigma_v R; the angular rows stay zero (no angular rate published).
void fillCovariance(const StateCovariance& c, const Eigen::Quaterniond& q, nav_msgs::Odometry* m) {
  if (!c.valid) return;  // zero: unknown
  const Eigen::Matrix<double, 6, 6> P = c.poseBlock();
  const Eigen::Matrix3d R = q.toRotationMatrix();
  const Eigen::Matrix3d Pv = R.transpose() * c.P.block<3, 3>(StateCovariance::kV, StateCovariance::kV) * R;
  for (int r = 0; r < 6; ++r)
    for (int k = 0; k < 6; ++k) m->pose.covariance[6 * r + k] = P(r, k);
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) m->twist.covariance[6 * r + k] = Pv(r, k);
}

nav_msgs::OdometryPtr toOdometry(const NavState& s, const StateCovariance& cov, const std::string& world,
                                 const std::string& body) {
  nav_msgs::OdometryPtr m = boost::make_shared<nav_msgs::Odometry>();
  m->header.stamp.fromNSec(static_cast<uint64_t>(s.t_ns));
  m->header.frame_id = world;
  m->child_frame_id = body;
  m->pose.pose = toPose(s.p, s.q.normalized());
  // Odometry twist is in the child frame: v_b = R_w_b^T v_w.
  const Eigen::Vector3d v_b = s.q.normalized().conjugate() * s.v;
  m->twist.twist.linear.x = v_b.x();
  m->twist.twist.linear.y = v_b.y();
  m->twist.twist.linear.z = v_b.z();
  fillCovariance(cov, s.q.normalized(), m.get());
  return m;
}

// Field order of /vins_estimator/timing (the columns of timing_backend.csv after stamp_ns).
const char* kBackendTimingLabel =
    "stamp_sec,stamp_nsec,triangulation_ms,local_ba_ms,marginalization_ms,total_ms,keyframe,num_landmarks";

}  // namespace

EstimatorRos::EstimatorRos(ros::NodeHandle nh, ros::NodeHandle pnh, const std::string& runner)
    : cfg_(loadConfig(pnh, &config_file_)), runner_(runner), propagator_(Eigen::Vector3d(0, 0, cfg_.imu.g_norm)) {
  propagator_.setNoise(cfg_.imu);
  propagator_.setFaultLimits(cfg_.camera_timeout, cfg_.imu_timeout);
  buffer_.setLimits(bufferLimits(cfg_));
  pnh.param<std::string>("output_dir", output_dir_, "");
  if (output_dir_.empty()) output_dir_ = cfg_.output_path;
  if (output_dir_.empty())
    throw std::runtime_error("no output directory: set ~output_dir or output_path in " + config_file_);
  cfg_.output_path = output_dir_;
  pnh.param<std::string>("world_frame", frame_world_, "world");
  pnh.param<std::string>("body_frame", frame_body_, "body");

  estimator_ = std::make_unique<Estimator>(cfg_);
  buffer_.setTimeOffsetNs(estimator_->timeOffsetNs());  // a frame's interval ends at stamp + td (IMU clock)
  out_ = std::make_unique<RunOutputs>(output_dir_);  // throws naming the path
  out_->writeConfigUsed(config_file_, {{"output_path", "\"" + output_dir_ + "\""}});
  summary_.runner = runner_;
  summary_.source = "ros";
  wall0_ = std::chrono::steady_clock::now();
  cpu0_ = processCpuSeconds();
  writeSummary();

  pub_imu_prop_ = nh.advertise<nav_msgs::Odometry>("/vins_estimator/imu_propagate", 1000);
  pub_odom_ = nh.advertise<nav_msgs::Odometry>("/vins_estimator/odometry", 100);
  pub_path_ = nh.advertise<nav_msgs::Path>("/vins_estimator/path", 10);
  pub_cloud_ = nh.advertise<sensor_msgs::PointCloud>("/vins_estimator/point_cloud", 10);
  pub_extrinsic_ = nh.advertise<geometry_msgs::PoseArray>("/vins_estimator/extrinsic", 10);
  // angular_velocity = gyro bias b_g, linear_acceleration = accelerometer bias b_a (read by the tracker).
  pub_bias_ = nh.advertise<sensor_msgs::Imu>("/vins_estimator/bias", 10);
  pub_timing_ = nh.advertise<std_msgs::Float64MultiArray>("/vins_estimator/timing", 100);
  // Camera-IMU time offset td [s] (camera stamp + td = IMU time), latched: the tracker's eq. 1-3 interval.
  pub_td_ = nh.advertise<std_msgs::Float64>("/vins_estimator/td", 1, true);
  std_msgs::Float64 td0;
  td0.data = cfg_.td;
  pub_td_.publish(td0);
  path_.header.frame_id = frame_world_;

  sub_imu_ = nh.subscribe(cfg_.imu_topic, 4000, &EstimatorRos::imuCallback, this, ros::TransportHints().tcpNoDelay());
  sub_feature_ = nh.subscribe("/feature_tracker/feature", 2000, &EstimatorRos::featureCallback, this);
  sub_fe_timing_ = nh.subscribe("/feature_tracker/timing", 2000, &EstimatorRos::frontendTimingCallback, this);
  worker_ = std::thread(&EstimatorRos::processLoop, this);
  ROS_INFO("vins_estimator: config %s, IMU %s, features /feature_tracker/feature, outputs in %s",
           config_file_.c_str(), cfg_.imu_topic.c_str(), output_dir_.c_str());
}

EstimatorRos::~EstimatorRos() {
  running_ = false;
  buffer_.close();
  if (worker_.joinable()) worker_.join();
  writeSummary();
  std::lock_guard<std::mutex> lock(out_mutex_);
  out_->flush();
  ROS_INFO("vins_estimator: %lld frames, %lld keyframes, %lld resets; dropped %lld frames (%lld for a full queue, "
           "%lld in IMU outages), %lld IMU samples, %lld bad feature messages; latency max %.0f ms (%.0f ms from the "
           "frame stamp); outputs in %s",
           static_cast<long long>(summary_.frames), static_cast<long long>(summary_.keyframes),
           static_cast<long long>(summary_.resets), static_cast<long long>(summary_.dropped_frames),
           static_cast<long long>(buffer_.overflowFrames()), static_cast<long long>(buffer_.outageFrames()),
           static_cast<long long>(summary_.dropped_imu), static_cast<long long>(bad_feature_msgs_),
           summary_.latency_max_ms, summary_.stamp_latency_max_ms, output_dir_.c_str());
}

void EstimatorRos::imuCallback(const sensor_msgs::ImuConstPtr& msg) {
  vins_core::ImuSample s;
  s.t_ns = static_cast<int64_t>(msg->header.stamp.toNSec());
  s.acc = Eigen::Vector3d(msg->linear_acceleration.x, msg->linear_acceleration.y, msg->linear_acceleration.z);
  s.gyr = Eigen::Vector3d(msg->angular_velocity.x, msg->angular_velocity.y, msg->angular_velocity.z);
  if (s.acc.allFinite() && s.gyr.allFinite() &&
      vins_core::classifyStampJump(last_imu_ns_, s.t_ns, 1e9) == vins_core::StampJump::kBack) {
    // A restarted bag: the IMU timeline starts again (the buffer drops the old one; the estimator resets on the
    // first frame of the new timeline). Until then nothing is propagated on a state of the old clock.
    const std::string why = "IMU " + vins_core::describeStampJump(last_imu_ns_, s.t_ns, 1e9);
    ROS_WARN("vins_estimator: %s", why.c_str());
    {
      std::lock_guard<std::mutex> lock(out_mutex_);
      out_->addEvent(s.t_ns, "clock_jump", why);
    }
    std::lock_guard<std::mutex> lock(prop_mutex_);
    propagator_.clear();
    last_imu_ns_ = INT64_MIN;
  }
  if (!s.acc.allFinite() || !s.gyr.allFinite() || s.t_ns <= last_imu_ns_) {
    std::lock_guard<std::mutex> lock(out_mutex_);
    ++summary_.dropped_imu;
    out_->addEvent(s.t_ns, "dropped_imu", s.t_ns <= last_imu_ns_ ? "not after the previous sample" : "non-finite");
    ROS_WARN_THROTTLE(5.0, "vins_estimator: %s: skipped %lld IMU samples (non-finite or out of order)",
                      cfg_.imu_topic.c_str(), static_cast<long long>(summary_.dropped_imu));
    return;
  }
  last_imu_ns_ = s.t_ns;
  buffer_.addImu(s);
  NavState st;
  StateCovariance st_cov;
  bool have = false;
  std::vector<EstimatorEvent> events;
  {
    std::lock_guard<std::mutex> lock(prop_mutex_);
    propagator_.addImu(s.t_ns, s.acc, s.gyr);
    if (propagator_.initialized()) {
      st = propagator_.state();
      st_cov = propagator_.covariance();  // grows while stale (propagator.h)
      have = true;
    }
    events = propagator_.takeEvents();
  }
  std::lock_guard<std::mutex> lock(out_mutex_);
  logFaultEvents(events);
  ++summary_.imu_samples;
  if (!have) return;
  out_->addImuPropagate(st);
  pub_imu_prop_.publish(toOdometry(st, st_cov, frame_world_, frame_body_));
}

void EstimatorRos::logFaultEvents(const std::vector<EstimatorEvent>& events) {
  for (const EstimatorEvent& e : events) {
    if (e.event == "queue_overflow")  // one per dropped frame while the back end is behind: every event, few lines
      ROS_WARN_THROTTLE(5.0, "vins_estimator: %s: %s", e.event.c_str(), e.reason.c_str());
    else
      ROS_WARN("vins_estimator: %s: %s", e.event.c_str(), e.reason.c_str());
    out_->addEvent(e.stamp_ns, e.event, e.reason);
  }
}

void EstimatorRos::featureCallback(const sensor_msgs::PointCloudConstPtr& msg) {
  try {
    buffer_.addFrame(vins_core::decode(*msg));
  } catch (const vins_core::FeatureMsgError& e) {
    ++bad_feature_msgs_;
    ROS_WARN("vins_estimator: /feature_tracker/feature: message at %.6f s refused: %s", msg->header.stamp.toSec(),
             e.what());
    std::lock_guard<std::mutex> lock(out_mutex_);
    ++summary_.dropped_frames;
    out_->addEvent(static_cast<int64_t>(msg->header.stamp.toNSec()), "dropped_frame", e.what());
  }
}

void EstimatorRos::frontendTimingCallback(const std_msgs::Float64MultiArrayConstPtr& msg) {
  // Layout of feature_tracker's /feature_tracker/timing: stamp_sec, stamp_nsec, then the CSV columns.
  if (msg->data.size() != 11) {
    ROS_WARN_ONCE("vins_estimator: /feature_tracker/timing has %zu values, expected 11; not recorded",
                  msg->data.size());
    return;
  }
  const auto& d = msg->data;
  vins_core::FrontendTiming t;
  t.prediction_ms = d[2];
  t.tracking_ms = d[3];
  t.stereo_ms = d[4];
  t.detection_ms = d[5];
  t.ransac_ms = d[6];
  t.total_ms = d[7];
  t.detected = d[8] > 0.5;
  t.num_features = static_cast<int>(d[9]);
  t.num_stereo = static_cast<int>(d[10]);
  const int64_t stamp = static_cast<int64_t>(d[0]) * 1000000000LL + static_cast<int64_t>(d[1]);
  std::lock_guard<std::mutex> lock(out_mutex_);
  out_->addFrontendTiming(stamp, t);
}

void EstimatorRos::processLoop() {
  Measurement m;
  std::chrono::steady_clock::time_point stop_deadline{};
  for (;;) {
    // On shutdown (running_ false, buffer closed) the frames already buffered are still solved, for at most 10 s
    // (roslaunch escalates to SIGTERM after 15 s), so that a bag run ends with complete outputs.
    const bool popped = buffer_.waitPop(&m, std::chrono::milliseconds(100));
    {
      std::lock_guard<std::mutex> lock(out_mutex_);
      logFaultEvents(buffer_.takeEvents());  // overflow and IMU outage, also while no frame is ready
    }
    if (!popped) {
      if (!running_) break;
      continue;
    }
    if (!running_) {
      if (stop_deadline == std::chrono::steady_clock::time_point{})
        stop_deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      else if (std::chrono::steady_clock::now() > stop_deadline)
        break;
    }
    const int gaps_before = estimator_->imuGaps(), dropped_before = estimator_->droppedFrames();
    const EstimatorStatus st = estimator_->process(m);
    if (estimator_->imuGaps() > gaps_before)
      ROS_WARN("vins_estimator: %s: IMU gap over 50 ms before the frame at %.3f s (marked; %d gaps so far)",
               cfg_.imu_topic.c_str(), 1e-9 * m.frame.stamp_ns, estimator_->imuGaps());
    if (estimator_->droppedFrames() > dropped_before)
      ROS_WARN_THROTTLE(5.0, "vins_estimator: /feature_tracker/feature: frame at %.3f s dropped (duplicate or out of "
                        "order; %d so far)", 1e-9 * m.frame.stamp_ns, estimator_->droppedFrames());
    buffer_.setTimeOffsetNs(estimator_->timeOffsetNs());  // the next frames' intervals end at stamp + td
    if (st == EstimatorStatus::kTracking) {
      std::lock_guard<std::mutex> lock(prop_mutex_);
      propagator_.reset(estimator_->latestState(), estimator_->latestCovariance(), !estimator_->bridgingGap());
    } else if (st == EstimatorStatus::kReset) {
      std::lock_guard<std::mutex> lock(prop_mutex_);
      propagator_.clear();
      ROS_WARN("vins_estimator: reset at %.3f s: %s", 1e-9 * m.frame.stamp_ns,
               estimator_->lastResetReason().c_str());
    }
    std_msgs::Header header;
    header.stamp.fromNSec(static_cast<uint64_t>(m.frame.stamp_ns));
    header.frame_id = frame_world_;
    publishUpdate(header, st);
    {
      // Latencies to this publish: from the frame's arrival in the buffer and from its stamp (stream_clock.h).
      std::lock_guard<std::mutex> lock(out_mutex_);
      out_->recordUpdate(m, st, *estimator_, &summary_);
    }
    if (summary_.frames % 20 == 0) writeSummary();
  }
}

void EstimatorRos::publishUpdate(const std_msgs::Header& header, EstimatorStatus st) {
  const vins_core::BackendTiming& t = estimator_->lastTiming();
  if (pub_timing_.getNumSubscribers() > 0) {
    std_msgs::Float64MultiArrayPtr m = boost::make_shared<std_msgs::Float64MultiArray>();
    m->layout.dim.resize(1);
    m->layout.dim[0].label = kBackendTimingLabel;
    m->layout.dim[0].size = m->layout.dim[0].stride = 8;
    m->data = {static_cast<double>(header.stamp.sec), static_cast<double>(header.stamp.nsec), t.triangulation_ms,
               t.local_ba_ms, t.marginalization_ms, t.total_ms, t.keyframe ? 1.0 : 0.0,
               static_cast<double>(t.num_landmarks)};
    pub_timing_.publish(m);
  }
  // The bias goes out after every update, also while initializing (then the last tracked value, zero at first):
  // the tracker holds each pair for the bias of the previous one, as the offline runner feeds it (frame_gate.h).
  if (st == EstimatorStatus::kTracking) {
    const NavState s = estimator_->latestState();
    bias_g_ = s.b_g;
    bias_a_ = s.b_a;
  }
  std_msgs::Float64 td;  // before the bias: the tracker releases the next pair on the bias
  td.data = estimator_->timeOffset();
  pub_td_.publish(td);
  sensor_msgs::ImuPtr bias = boost::make_shared<sensor_msgs::Imu>();
  bias->header.stamp = header.stamp;
  bias->header.frame_id = frame_body_;
  bias->orientation_covariance[0] = -1;  // no orientation in this message
  bias->angular_velocity.x = bias_g_.x();
  bias->angular_velocity.y = bias_g_.y();
  bias->angular_velocity.z = bias_g_.z();
  bias->linear_acceleration.x = bias_a_.x();
  bias->linear_acceleration.y = bias_a_.y();
  bias->linear_acceleration.z = bias_a_.z();
  pub_bias_.publish(bias);
  if (st != EstimatorStatus::kTracking) return;
  const NavState s = estimator_->latestState();
  pub_odom_.publish(toOdometry(s, estimator_->latestCovariance(), frame_world_, frame_body_));

  geometry_msgs::PoseStamped ps;
  ps.header = header;
  ps.header.stamp.fromNSec(static_cast<uint64_t>(s.t_ns));  // the state's time: camera stamp + td (IMU clock)
  ps.pose = toPose(s.p, s.q.normalized());
  path_.header.stamp = header.stamp;
  path_.poses.push_back(ps);
  // Bounded, so that memory and the cost of each publish stay flat over a long flight (vins-tools soak: the whole
  // path grew the process by ~14 MB in 30 min): the newest kPathKeep to 2 kPathKeep poses, trimmed in halves so the
  // trim is O(1) per pose on average. The full trajectory is in trajectory.tum.
  if (path_.poses.size() >= 2 * kPathKeep)
    path_.poses.erase(path_.poses.begin(), path_.poses.begin() + kPathKeep);
  pub_path_.publish(path_);

  tf::Transform T;
  T.setOrigin(tf::Vector3(s.p.x(), s.p.y(), s.p.z()));
  const Eigen::Quaterniond q = s.q.normalized();
  T.setRotation(tf::Quaternion(q.x(), q.y(), q.z(), q.w()));
  tf_.sendTransform(tf::StampedTransform(T, ps.header.stamp, frame_world_, frame_body_));

  if (pub_cloud_.getNumSubscribers() > 0) {
    sensor_msgs::PointCloudPtr cloud = boost::make_shared<sensor_msgs::PointCloud>();
    cloud->header = header;
    for (const Eigen::Vector3d& p : estimator_->landmarks()) {
      geometry_msgs::Point32 q32;
      q32.x = static_cast<float>(p.x());
      q32.y = static_cast<float>(p.y());
      q32.z = static_cast<float>(p.z());
      cloud->points.push_back(q32);
    }
    pub_cloud_.publish(cloud);
  }
  if (pub_extrinsic_.getNumSubscribers() > 0) {
    geometry_msgs::PoseArrayPtr ext = boost::make_shared<geometry_msgs::PoseArray>();
    ext->header.stamp = header.stamp;
    ext->header.frame_id = frame_body_;
    for (int c = 0; c < 2; ++c) {  // T_b_c0, T_b_c1
      const Eigen::Matrix4d T_b_c = estimator_->extrinsic(c);
      ext->poses.push_back(toPose(T_b_c.topRightCorner<3, 1>(),
                                  Eigen::Quaterniond(Eigen::Matrix3d(T_b_c.topLeftCorner<3, 3>()))));
    }
    pub_extrinsic_.publish(ext);
  }
}

void EstimatorRos::writeSummary() {
  std::lock_guard<std::mutex> lock(out_mutex_);
  summary_.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count();
  summary_.cpu_s = processCpuSeconds() - cpu0_;  // the whole process (both nodelets when in one manager)
  RunSummary s = summary_;
  s.dropped_frames += buffer_.droppedFrames();
  s.dropped_imu += buffer_.droppedImu();
  s.queue_overflow_frames = buffer_.overflowFrames();
  s.imu_outage_frames = buffer_.outageFrames();
  s.imu_outages = buffer_.imuOutages();
  {
    std::lock_guard<std::mutex> plock(prop_mutex_);
    s.stale_outputs = propagator_.staleEpisodes();
  }
  out_->writeSummary(s);
}

}  // namespace vins_estimator
