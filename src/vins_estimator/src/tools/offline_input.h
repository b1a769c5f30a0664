// Inputs of the offline runner: an EuRoC/ASL folder (OpenCV) or a ROS bag (rosbag C++ API, no roscore). Both are
// checked completely before the run starts (InputError naming the file, topic or line), then streamed in time
// order to a sink: IMU samples and stereo pairs, images converted to mono8.
#pragma once

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <cv_bridge/cv_bridge.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/image_encodings.h>

#include "feature_tracker/calibration.h"
#include "feature_tracker/feature_frame.h"

namespace vins_offline {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct InputSpec {
  std::string imu_topic, image0_topic, image1_topic;
  int64_t pair_tolerance_ns = 3'000'000;
  feature_tracker::CameraCalib cam0, cam1;  // sizes the images must have
  std::string config_file;                  // named in size errors
};

// What a source hands to the pipeline, in time order.
struct Sink {
  std::function<void(int64_t t_ns, const Eigen::Vector3d& acc, const Eigen::Vector3d& gyr)> imu;
  std::function<void(int64_t t_ns, const cv::Mat& left, const cv::Mat& right)> stereo;
  // Externally tracked features (--features): a frame that bypasses the front end.
  std::function<void(const feature_tracker::FeatureFrame& frame)> features;
  std::function<void(const std::string& what, const std::string& reason)> skipped;  // a frame or sample dropped
};

class Source {
 public:
  virtual ~Source() = default;
  virtual std::string describe() const = 0;
  virtual void run(const Sink& sink) = 0;  // throws InputError on a read error mid-run
};

inline void checkSize(const cv::Mat& img, const feature_tracker::CameraCalib& cam, const std::string& where,
                      const InputSpec& spec) {
  if (img.cols != cam.width || img.rows != cam.height) {
    std::ostringstream os;
    os << where << ": image is " << img.cols << "x" << img.rows << " but the configuration " << spec.config_file
       << " says " << cam.width << "x" << cam.height;
    throw InputError(os.str());
  }
}

// ------------------------------------------------------------------------------------------------ ASL folder
class AslSource : public Source {
 public:
  AslSource(const std::string& dir, const InputSpec& spec) : spec_(spec) {
    namespace fs = std::filesystem;
    root_ = fs::path(dir);
    if (fs::is_directory(root_ / "mav0")) root_ /= "mav0";
    if (!fs::is_directory(root_)) throw InputError("ASL folder " + dir + " does not exist");
    const auto cam0 = readCamCsv(root_ / "cam0");
    const auto cam1 = readCamCsv(root_ / "cam1");
    readImuCsv(root_ / "imu0" / "data.csv");
    // Pair by stamp with the tracker's tolerance; unpaired rows (EuRoC lists a few cam1-only stamps) are skipped.
    size_t j = 0;
    for (const auto& [t0, f0] : cam0) {
      while (j < cam1.size() && cam1[j].first < t0 - spec.pair_tolerance_ns) ++j;
      if (j < cam1.size() && std::llabs(cam1[j].first - t0) <= spec.pair_tolerance_ns) {
        pairs_.push_back({t0, f0, cam1[j].second});
        ++j;
      }
    }
    if (pairs_.empty()) throw InputError("ASL folder " + root_.string() + ": no cam0/cam1 images share a stamp");
    // IMU only around the images (EuRoC excerpts ship the whole sequence's IMU): from 1 s before the first pair to
    // 0.1 s after the last, as vins-tools euroc2bag clips it, so that bag and folder runs see the same samples.
    const int64_t lo = pairs_.front().t - 1'000'000'000LL, hi = pairs_.back().t + 100'000'000LL;
    imu_.erase(std::remove_if(imu_.begin(), imu_.end(), [&](const Imu& s) { return s.t < lo || s.t > hi; }),
               imu_.end());
    if (imu_.empty()) throw InputError("ASL folder " + root_.string() + ": imu0/data.csv has no sample near the images");
    for (const Pair& p : pairs_) {
      for (const auto& f : {p.left, p.right})
        if (!fs::is_regular_file(f)) throw InputError("ASL folder: image file " + f.string() + " is missing");
    }
    // Size check on the first pair, before anything runs.
    checkSize(load(pairs_.front().left), spec.cam0, pairs_.front().left.string(), spec);
    checkSize(load(pairs_.front().right), spec.cam1, pairs_.front().right.string(), spec);
  }

  std::string describe() const override {
    return "ASL folder " + root_.string() + " (" + std::to_string(pairs_.size()) + " stereo pairs, " +
           std::to_string(imu_.size()) + " IMU samples)";
  }

  void run(const Sink& sink) override {
    // Merge by stamp; an IMU sample at the same stamp as a pair goes first (it belongs to the interval ending there).
    size_t i = 0;
    for (const Pair& p : pairs_) {
      while (i < imu_.size() && imu_[i].t <= p.t) {
        sink.imu(imu_[i].t, imu_[i].acc, imu_[i].gyr);
        ++i;
      }
      cv::Mat left = load(p.left), right = load(p.right);
      if (left.size() != cv::Size(spec_.cam0.width, spec_.cam0.height) ||
          right.size() != cv::Size(spec_.cam1.width, spec_.cam1.height)) {
        sink.skipped(p.left.string(), "unreadable image or size differs from the configuration");
        continue;
      }
      sink.stereo(p.t, left, right);
    }
    for (; i < imu_.size(); ++i) sink.imu(imu_[i].t, imu_[i].acc, imu_[i].gyr);
  }

 private:
  struct Pair {
    int64_t t;
    std::filesystem::path left, right;
  };
  struct Imu {
    int64_t t;
    Eigen::Vector3d acc, gyr;
  };
  static cv::Mat load(const std::filesystem::path& f) { return cv::imread(f.string(), cv::IMREAD_GRAYSCALE); }

  static std::vector<std::string> splitCsv(const std::string& line) {
    std::vector<std::string> out;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) {
      cell.erase(0, cell.find_first_not_of(" \t\r"));
      cell.erase(cell.find_last_not_of(" \t\r") + 1);
      out.push_back(cell);
    }
    return out;
  }

  std::vector<std::pair<int64_t, std::filesystem::path>> readCamCsv(const std::filesystem::path& cam) {
    const auto csv = cam / "data.csv";
    std::ifstream in(csv);
    if (!in) throw InputError("ASL folder: " + csv.string() + " is missing");
    std::vector<std::pair<int64_t, std::filesystem::path>> rows;
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
      ++n;
      if (line.empty() || line[0] == '#' || line.find_first_not_of(" \t\r") == std::string::npos) continue;
      const auto c = splitCsv(line);
      try {
        if (c.size() < 2) throw std::invalid_argument("columns");
        rows.emplace_back(std::stoll(c[0]), cam / "data" / c[1]);
      } catch (const std::exception&) {
        throw InputError(csv.string() + ":" + std::to_string(n) + ": expected 'timestamp_ns,filename', got '" +
                         line + "'");
      }
    }
    if (rows.empty()) throw InputError(csv.string() + " lists no images");
    std::sort(rows.begin(), rows.end());
    return rows;
  }

  void readImuCsv(const std::filesystem::path& csv) {
    std::ifstream in(csv);
    if (!in) throw InputError("ASL folder: " + csv.string() + " is missing");
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
      ++n;
      if (line.empty() || line[0] == '#' || line.find_first_not_of(" \t\r") == std::string::npos) continue;
      const auto c = splitCsv(line);
      try {
        if (c.size() < 7) throw std::invalid_argument("columns");
        Imu s;
        s.t = std::stoll(c[0]);
        s.gyr = Eigen::Vector3d(std::stod(c[1]), std::stod(c[2]), std::stod(c[3]));  // EuRoC: w then a
        s.acc = Eigen::Vector3d(std::stod(c[4]), std::stod(c[5]), std::stod(c[6]));
        imu_.push_back(s);
      } catch (const std::exception&) {
        throw InputError(csv.string() + ":" + std::to_string(n) + ": expected 'timestamp_ns,wx,wy,wz,ax,ay,az', got '" +
                         line + "'");
      }
    }
    if (imu_.empty()) throw InputError(csv.string() + " holds no IMU samples");
    std::stable_sort(imu_.begin(), imu_.end(), [](const Imu& a, const Imu& b) { return a.t < b.t; });
  }

  InputSpec spec_;
  std::filesystem::path root_;
  std::vector<Pair> pairs_;
  std::vector<Imu> imu_;
};

// ------------------------------------------------------------------------------------------------ ROS bag
// mono8 copy of an image message (rgb8/bgr8/rgba8/bgra8 greyed, mono16 top byte); empty with a reason otherwise.
inline cv::Mat imageToMono(const sensor_msgs::Image& msg, std::string* reason) {
  namespace enc = sensor_msgs::image_encodings;
  try {
    const std::string& e = msg.encoding;
    if (e == enc::MONO8 || e == enc::TYPE_8UC1) return cv_bridge::toCvCopy(msg, e)->image;
    if (e == enc::RGB8 || e == enc::BGR8 || e == enc::RGBA8 || e == enc::BGRA8)
      return cv_bridge::toCvCopy(msg, enc::MONO8)->image;
    if (e == enc::MONO16 || e == enc::TYPE_16UC1) {
      cv::Mat out;
      cv_bridge::toCvCopy(msg, e)->image.convertTo(out, CV_8U, 1.0 / 256.0);
      return out;
    }
    *reason = "unsupported encoding '" + e + "'";
  } catch (const cv_bridge::Exception& ex) {
    *reason = std::string("cannot convert the image: ") + ex.what();
  }
  return cv::Mat();
}

class BagSource : public Source {
 public:
  BagSource(const std::string& path, const InputSpec& spec) : path_(path), spec_(spec) {
    if (!std::filesystem::is_regular_file(path)) throw InputError("bag " + path + " does not exist");
    try {
      bag_.open(path, rosbag::bagmode::Read);
    } catch (const rosbag::BagException& e) {
      throw InputError("bag " + path + " is corrupt or not a ROS bag: " + e.what());
    }
    try {
      rosbag::View all(bag_);
      if (all.size() == 0) throw InputError("bag " + path + " is empty (no messages)");
      std::map<std::string, std::pair<std::string, size_t>> present;  // topic -> (type, count)
      for (const rosbag::ConnectionInfo* c : all.getConnections()) present[c->topic].first = c->datatype;
      for (auto& [topic, tc] : present) tc.second = rosbag::View(bag_, rosbag::TopicQuery(topic)).size();
      std::string listing;
      for (const auto& [topic, tc] : present)
        listing += "\n  " + topic + " (" + tc.first + ", " + std::to_string(tc.second) + " messages)";
      const std::vector<std::pair<std::string, std::string>> want = {
          {spec.image0_topic, "sensor_msgs/Image"}, {spec.image1_topic, "sensor_msgs/Image"},
          {spec.imu_topic, "sensor_msgs/Imu"}};
      std::string missing;
      for (const auto& [topic, type] : want) {
        auto it = present.find(topic);
        if (it == present.end() || it->second.second == 0)
          missing += "\n  " + topic + " (" + type + ")";
        else if (it->second.first != type)
          throw InputError("bag " + path + ": topic " + topic + " holds " + it->second.first + ", expected " + type);
      }
      if (!missing.empty())
        throw InputError("bag " + path + " has no messages on the configured topic(s):" + missing +
                         "\nit holds:" + listing + "\n(topics come from " + spec.config_file + ")");
      counts_ = {present[spec.image0_topic].second, present[spec.image1_topic].second, present[spec.imu_topic].second};
      // Size check of the first image of each camera.
      for (int s = 0; s < 2; ++s) {
        const std::string& topic = s == 0 ? spec.image0_topic : spec.image1_topic;
        rosbag::View v(bag_, rosbag::TopicQuery(topic));
        sensor_msgs::ImageConstPtr img = v.begin()->instantiate<sensor_msgs::Image>();
        std::string reason;
        const cv::Mat m = img ? imageToMono(*img, &reason) : cv::Mat();
        if (m.empty()) throw InputError("bag " + path + " topic " + topic + ": " + reason);
        checkSize(m, s == 0 ? spec.cam0 : spec.cam1, "bag " + path + " topic " + topic, spec);
      }
    } catch (const rosbag::BagException& e) {
      throw InputError("bag " + path + " cannot be read (corrupt?): " + e.what());
    } catch (const ros::Exception& e) {
      throw InputError("bag " + path + " cannot be read (corrupt?): " + e.what());
    }
  }

  std::string describe() const override {
    return "bag " + path_ + " (" + std::to_string(counts_[0]) + " + " + std::to_string(counts_[1]) + " images, " +
           std::to_string(counts_[2]) + " IMU samples)";
  }

  void run(const Sink& sink) override {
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
        cv::Mat mono = imageToMono(*img, &reason);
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
      throw InputError("bag " + path_ + " became unreadable mid-run (corrupt chunk?): " + e.what());
    } catch (const ros::Exception& e) {
      throw InputError("bag " + path_ + " became unreadable mid-run (corrupt chunk?): " + e.what());
    }
  }

 private:
  std::string path_;
  InputSpec spec_;
  rosbag::Bag bag_;
  std::vector<size_t> counts_;
};

}  // namespace vins_offline
