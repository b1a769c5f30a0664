#include "vins_estimator/run_outputs.h"

#include "vins_core/json_format.h"

#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

namespace vins_estimator {

namespace fs = std::filesystem;

double processCpuSeconds() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_utime.tv_sec + ru.ru_stime.tv_sec + 1e-6 * (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

namespace {
// Stamps in seconds keep nanosecond digits.
std::string jsonFixed(double v) { return vins_core::jsonNumber(v, "%.9f"); }
}  // namespace

struct RunOutputs::File {
  std::string path;
  FILE* fp = nullptr;
  File(const std::string& p, const char* header) : path(p) {
    fp = std::fopen(p.c_str(), "w");
    if (!fp) throw std::runtime_error("cannot write run output file " + p);
    if (header) std::fputs(header, fp);
  }
  ~File() {
    if (fp) std::fclose(fp);
  }
  void line(const std::string& s, bool flush_now = true) {
    std::fputs(s.c_str(), fp);
    std::fputc('\n', fp);
    if (flush_now) std::fflush(fp);
  }
};

RunOutputs::RunOutputs(const std::string& dir) : dir_(dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw std::runtime_error("cannot create output directory " + dir + ": " +
                                                             ec.message());
  const auto p = [&](const char* name) { return (fs::path(dir) / name).string(); };
  traj_ = std::make_unique<File>(p("trajectory.tum"), nullptr);
  imu_ = std::make_unique<File>(p("imu_propagate.tum"), nullptr);
  fe_ = std::make_unique<File>(p("timing_frontend.csv"),
                               "stamp_ns,prediction_ms,tracking_ms,stereo_ms,detection_ms,ransac_ms,total_ms,"
                               "detected,num_features,num_stereo\n");
  be_ = std::make_unique<File>(p("timing_backend.csv"),
                               "stamp_ns,triangulation_ms,local_ba_ms,marginalization_ms,total_ms,keyframe,"
                               "num_landmarks,latency_ms,stamp_latency_ms\n");
  init_ = std::make_unique<File>(p("init_log.jsonl"), nullptr);
  events_ = std::make_unique<File>(p("events.jsonl"), nullptr);
  ext_ = std::make_unique<File>(p("extrinsics.csv"), "stamp_ns,camera,px,py,pz,qx,qy,qz,qw\n");
  cov_ = std::make_unique<File>(p("covariance.csv"), (covarianceHeader() + "\n").c_str());
  td_ = std::make_unique<File>(p("time_offset.csv"), "stamp_ns,td_s\n");
}

std::string RunOutputs::covarianceHeader() {
  static const char* const kAxes[9] = {"px", "py", "pz", "rx", "ry", "rz", "vx", "vy", "vz"};
  std::string h = "stamp_ns,anchor_stamp_ns,anchor_px,anchor_py,anchor_pz,anchor_qx,anchor_qy,anchor_qz,anchor_qw";
  for (int r = 0; r < 9; ++r)
    for (int c = r; c < 9; ++c) h += std::string(",cov_") + kAxes[r] + "_" + kAxes[c];
  return h;
}

void RunOutputs::addCovariance(int64_t stamp_ns, const StateCovariance& cov) {
  char buf[256];
  const Eigen::Quaterniond q = cov.anchor_q.normalized();
  std::snprintf(buf, sizeof(buf), "%lld,%lld,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f", static_cast<long long>(stamp_ns),
                static_cast<long long>(cov.anchor_stamp_ns), cov.anchor_p.x(), cov.anchor_p.y(), cov.anchor_p.z(),
                q.x(), q.y(), q.z(), q.w());
  std::string line = buf;
  for (int r = 0; r < 9; ++r)
    for (int c = r; c < 9; ++c) {
      std::snprintf(buf, sizeof(buf), ",%.6e", cov.P(r, c));
      line += buf;
    }
  cov_->line(line);
}

RunOutputs::~RunOutputs() = default;

std::string RunOutputs::tumLine(const NavState& s) {
  const Eigen::Quaterniond q = s.q.normalized();
  char buf[256];
  // Integer seconds + nanoseconds: exact stamps without double rounding.
  const int64_t sec = s.t_ns / 1000000000LL, nsec = s.t_ns % 1000000000LL;
  std::snprintf(buf, sizeof(buf), "%lld.%09lld %.9f %.9f %.9f %.9f %.9f %.9f %.9f", static_cast<long long>(sec),
                static_cast<long long>(nsec), s.p.x(), s.p.y(), s.p.z(), q.x(), q.y(), q.z(), q.w());
  return buf;
}

void RunOutputs::addTrajectory(const NavState& s) { traj_->line(tumLine(s)); }

void RunOutputs::addImuPropagate(const NavState& s) {
  // IMU rate: flush in batches (an interrupted run loses at most 0.25 s of it).
  imu_->line(tumLine(s), ++imu_lines_ % 50 == 0);
}

void RunOutputs::addExtrinsics(int64_t stamp_ns, const Eigen::Matrix4d& T_b_c0, const Eigen::Matrix4d& T_b_c1) {
  int cam = 0;
  for (const Eigen::Matrix4d* T : {&T_b_c0, &T_b_c1}) {
    const Eigen::Quaterniond q(Eigen::Matrix3d(T->topLeftCorner<3, 3>()));
    char buf[256];
    std::snprintf(buf, sizeof(buf), "%lld,%d,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f", static_cast<long long>(stamp_ns),
                  cam++, (*T)(0, 3), (*T)(1, 3), (*T)(2, 3), q.x(), q.y(), q.z(), q.w());
    ext_->line(buf, false);
  }
}

void RunOutputs::addFrontendTiming(int64_t stamp_ns, const vins_core::FrontendTiming& t) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%lld,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%d,%d,%d", static_cast<long long>(stamp_ns),
                t.prediction_ms, t.tracking_ms, t.stereo_ms, t.detection_ms, t.ransac_ms, t.total_ms,
                t.detected ? 1 : 0, t.num_features, t.num_stereo);
  fe_->line(buf);
}

void RunOutputs::addBackendTiming(int64_t stamp_ns, const vins_core::BackendTiming& t, double latency_ms,
                                  double stamp_latency_ms) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%lld,%.4f,%.4f,%.4f,%.4f,%d,%d,%.4f,%.4f", static_cast<long long>(stamp_ns),
                t.triangulation_ms, t.local_ba_ms, t.marginalization_ms, t.total_ms, t.keyframe ? 1 : 0,
                t.num_landmarks, latency_ms, stamp_latency_ms);
  be_->line(buf);
}

void RunOutputs::addInitAttempt(const InitAttempt& a) { init_->line(toJson(a)); }  // init_log.h owns the format

void RunOutputs::addEvent(int64_t stamp_ns, const std::string& event, const std::string& reason) {
  events_->line("{\"stamp_ns\": " + std::to_string(stamp_ns) + ", \"event\": \"" + vins_core::jsonEscape(event) +
                "\", \"reason\": \"" + vins_core::jsonEscape(reason) + "\"}");
}

void RunOutputs::addEvents(const std::vector<EstimatorEvent>& events) {
  for (const EstimatorEvent& e : events) addEvent(e.stamp_ns, e.event, e.reason);
}

void RunOutputs::writeSummary(const RunSummary& s) {
  const std::string path = (fs::path(dir_) / "summary.json").string();
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw std::runtime_error("cannot write run output file " + path);
    out << "{\n"
        << "  \"runner\": \"" << vins_core::jsonEscape(s.runner) << "\",\n"
        << "  \"source\": \"" << vins_core::jsonEscape(s.source) << "\",\n"
        << "  \"frames\": " << s.frames << ",\n"
        << "  \"keyframes\": " << s.keyframes << ",\n"
        << "  \"resets\": " << s.resets << ",\n"
        << "  \"imu_samples\": " << s.imu_samples << ",\n"
        << "  \"dropped_frames\": " << s.dropped_frames << ",\n"
        << "  \"dropped_imu\": " << s.dropped_imu << ",\n"
        << "  \"queue_overflow_frames\": " << s.queue_overflow_frames << ",\n"
        << "  \"imu_outage_frames\": " << s.imu_outage_frames << ",\n"
        << "  \"imu_outages\": " << s.imu_outages << ",\n"
        << "  \"stale_outputs\": " << s.stale_outputs << ",\n"
        << "  \"latency_max_ms\": " << vins_core::jsonNumber(s.latency_max_ms) << ",\n"
        << "  \"stamp_latency_max_ms\": " << vins_core::jsonNumber(s.stamp_latency_max_ms) << ",\n"
        << "  \"initialized\": " << (s.init_time_s >= 0 ? "true" : "false") << ",\n"
        << "  \"first_frame_s\": " << (s.first_frame_s >= 0 ? jsonFixed(s.first_frame_s) : "null") << ",\n"
        << "  \"init_time_s\": " << (s.init_time_s >= 0 ? vins_core::jsonNumber(s.init_time_s) : "null") << ",\n"
        << "  \"data_s\": " << vins_core::jsonNumber(s.data_s) << ",\n"
        << "  \"wall_s\": " << vins_core::jsonNumber(s.wall_s) << ",\n"
        << "  \"cpu_s\": " << vins_core::jsonNumber(s.cpu_s) << ",\n"
        << "  \"imu_prediction\": " << (s.imu_prediction ? "true" : "false") << ",\n"
        << "  \"stereo_matches\": " << s.stereo_matches << ",\n"
        << "  \"stereo_epipolar_median_px\": "
        << (s.stereo_matches > 0 ? vins_core::jsonNumber(s.stereo_epipolar_median_px) : "null") << ",\n"
        << "  \"stereo_epipolar_rejected_share\": "
        << (s.stereo_matches > 0 ? vins_core::jsonNumber(s.stereo_epipolar_rejected_share) : "null") << ",\n"
        << "  \"stereo_calibration_warnings\": " << s.stereo_calibration_warnings << "\n"
        << "}\n";
  }
  fs::rename(tmp, path);  // readers never see a half-written summary
}

void RunOutputs::writeConfigUsed(const std::string& source_yaml,
                                 const std::map<std::string, std::string>& overrides) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(source_yaml);
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot read configuration " + source_yaml + ": " + e.what());
  }
  for (const auto& [key, value] : overrides) {
    // Walk "a.b.c" down the mapping; yaml-cpp nodes are handles, so assigning through them edits root.
    YAML::Node node = root;
    std::stringstream ss(key);
    std::string part;
    std::vector<std::string> parts;
    while (std::getline(ss, part, '.')) parts.push_back(part);
    for (size_t i = 0; i + 1 < parts.size(); ++i) node.reset(node[parts[i]]);
    node[parts.back()] = YAML::Load(value);
  }
  const std::string path = (fs::path(dir_) / "config_used.yaml").string();
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write run output file " + path);
  out << "# configuration used by this run; read from " << source_yaml << "\n";
  YAML::Emitter em;
  em << root;
  out << em.c_str() << "\n";
}

void RunOutputs::recordUpdate(const Measurement& m, EstimatorStatus status, Estimator& est, RunSummary* summary) {
  const vins_core::FeatureFrame& frame = m.frame;
  const int64_t now = steadyNowNs();
  const double latency_ms = 1e-6 * static_cast<double>(now - m.arrival_ns);
  const double stamp_latency_ms = 1e-6 * static_cast<double>(now - m.capture_ns);
  ++summary->frames;
  summary->latency_max_ms = std::max(summary->latency_max_ms, latency_ms);
  summary->stamp_latency_max_ms = std::max(summary->stamp_latency_max_ms, stamp_latency_ms);
  if (summary->first_frame_s < 0) summary->first_frame_s = 1e-9 * static_cast<double>(frame.stamp_ns);
  summary->data_s = 1e-9 * static_cast<double>(frame.stamp_ns) - summary->first_frame_s;
  addBackendTiming(frame.stamp_ns, est.lastTiming(), latency_ms, stamp_latency_ms);
  if (status == EstimatorStatus::kTracking) {
    addTrajectory(est.latestState());
    addExtrinsics(frame.stamp_ns, est.extrinsic(0), est.extrinsic(1));
    const StateCovariance cov = est.latestCovariance();
    if (cov.valid) addCovariance(est.latestState().t_ns, cov);
    char buf[64];  // camera stamp + td = IMU time (estimate_td)
    std::snprintf(buf, sizeof(buf), "%lld,%.9f", static_cast<long long>(frame.stamp_ns), est.timeOffset());
    td_->line(buf);
  }
  const auto& log = est.initLog();
  if (log.size() < init_written_) init_written_ = 0;  // the estimator started a new log
  for (; init_written_ < log.size(); ++init_written_) {
    const InitAttempt& a = log[init_written_];
    addInitAttempt(a);
    if (a.result == InitResult::kSuccess && summary->init_time_s < 0)
      summary->init_time_s = 1e-9 * static_cast<double>(a.stamp_ns) - summary->first_frame_s;
  }
  addEvents(est.takeEvents());
  summary->resets = est.resetCount();
  summary->keyframes = est.keyframes();
}

void RunOutputs::flush() {
  for (File* f : {traj_.get(), imu_.get(), fe_.get(), be_.get(), init_.get(), events_.get(), ext_.get(), cov_.get(), td_.get()})
    std::fflush(f->fp);
}

}  // namespace vins_estimator
