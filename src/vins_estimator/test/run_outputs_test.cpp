// RunOutputs: the file formats of docs/architecture.md "Outputs of one run".
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>
#include <fstream>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "vins_estimator/run_outputs.h"

namespace fs = std::filesystem;
using vins_estimator::RunOutputs;

namespace {
std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
fs::path freshDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("run_outputs_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}
}  // namespace

TEST(RunOutputs, TumLineKeepsNanosecondsAndNormalizesTheQuaternion) {
  vins_estimator::NavState s;
  s.t_ns = 1403715273262142976LL;
  s.p = Eigen::Vector3d(1.5, -2.25, 0.125);
  s.q = Eigen::Quaterniond(2.0, 0.0, 0.0, 0.0);  // not unit: written normalized
  EXPECT_EQ(RunOutputs::tumLine(s),
            "1403715273.262142976 1.500000000 -2.250000000 0.125000000 0.000000000 0.000000000 0.000000000 "
            "1.000000000");
}

TEST(RunOutputs, WritesEveryFileWithItsHeader) {
  const fs::path d = freshDir("files");
  {
    RunOutputs out((d / "a" / "b").string());  // parents created
    vins_estimator::NavState s;
    s.t_ns = 2'000'000'001;
    out.addTrajectory(s);
    out.addImuPropagate(s);
    vins_core::FrontendTiming ft;
    ft.total_ms = 3.25;
    ft.detected = true;
    ft.num_features = 150;
    ft.num_stereo = 120;
    out.addFrontendTiming(7, ft);
    vins_core::BackendTiming bt;
    bt.total_ms = 9.5;
    bt.keyframe = true;
    bt.num_landmarks = 80;
    out.addBackendTiming(7, bt, 12.5, 20.25);
    out.addEvent(7, "reset", "a \"quoted\" reason");
    vins_estimator::RunSummary sum;
    sum.frames = 3;
    sum.init_time_s = 0.5;
    sum.first_frame_s = 1403715273.262142976;
    sum.queue_overflow_frames = 4;
    sum.latency_max_ms = 61.5;
    sum.stamp_latency_max_ms = 70.5;
    out.writeSummary(sum);
  }
  const fs::path o = d / "a" / "b";
  EXPECT_EQ(slurp(o / "trajectory.tum"), "2.000000001 0.000000000 0.000000000 0.000000000 0.000000000 0.000000000 "
                                         "0.000000000 1.000000000\n");
  EXPECT_EQ(slurp(o / "imu_propagate.tum"), slurp(o / "trajectory.tum"));
  EXPECT_EQ(slurp(o / "timing_frontend.csv"),
            "stamp_ns,prediction_ms,tracking_ms,stereo_ms,detection_ms,ransac_ms,total_ms,detected,num_features,"
            "num_stereo\n7,0.0000,0.0000,0.0000,0.0000,0.0000,3.2500,1,150,120\n");
  EXPECT_EQ(slurp(o / "timing_backend.csv"),
            "stamp_ns,triangulation_ms,local_ba_ms,marginalization_ms,total_ms,keyframe,num_landmarks,latency_ms,"
            "stamp_latency_ms\n7,0.0000,0.0000,0.0000,9.5000,1,80,12.5000,20.2500\n");
  EXPECT_EQ(slurp(o / "events.jsonl"),
            "{\"stamp_ns\": 7, \"event\": \"reset\", \"reason\": \"a \\\"quoted\\\" reason\"}\n");
  const YAML::Node summary = YAML::LoadFile((o / "summary.json").string());  // JSON is YAML
  EXPECT_EQ(summary["frames"].as<int>(), 3);
  EXPECT_TRUE(summary["initialized"].as<bool>());
  EXPECT_DOUBLE_EQ(summary["init_time_s"].as<double>(), 0.5);
  EXPECT_NEAR(summary["first_frame_s"].as<double>(), 1403715273.262143, 1e-6);
  EXPECT_EQ(summary["queue_overflow_frames"].as<int>(), 4);
  EXPECT_DOUBLE_EQ(summary["latency_max_ms"].as<double>(), 61.5);
  EXPECT_DOUBLE_EQ(summary["stamp_latency_max_ms"].as<double>(), 70.5);
  fs::remove_all(d);
}

TEST(RunOutputs, ConfigUsedAppliesOverrides) {
  const fs::path d = freshDir("config");
  fs::create_directories(d);
  {
    std::ofstream cfg(d / "in.yaml");
    cfg << "output_path: \"/x\"\nfeature_tracker:\n  use_imu_prediction: true\n  max_cnt: 200\n";
  }
  {
    RunOutputs out((d / "run").string());
    out.writeConfigUsed((d / "in.yaml").string(),
                        {{"feature_tracker.use_imu_prediction", "false"}, {"output_path", "\"/y\""}});
  }
  const YAML::Node used = YAML::LoadFile((d / "run" / "config_used.yaml").string());
  EXPECT_FALSE(used["feature_tracker"]["use_imu_prediction"].as<bool>());
  EXPECT_EQ(used["feature_tracker"]["max_cnt"].as<int>(), 200);
  EXPECT_EQ(used["output_path"].as<std::string>(), "/y");
  fs::remove_all(d);
}

TEST(RunOutputs, UnwritableDirectoryThrowsNamingIt) {
  try {
    RunOutputs out("/proc/definitely/not/writable");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/proc/definitely/not/writable"), std::string::npos) << e.what();
  }
}

namespace vins_estimator {
// covariance.csv: the header names 9 + 45 columns; a row holds the gauge frame and the upper triangle, row-major.
TEST(RunOutputs, CovarianceRowIsTheUpperTriangleUnderItsHeader) {
  const fs::path d = freshDir("cov");
  StateCovariance c;
  c.valid = true;
  for (int r = 0; r < 15; ++r)
    for (int k = 0; k < 15; ++k) c.P(r, k) = 1.0 + r * 15 + k;  // entry (r, k) identifies itself
  c.anchor_stamp_ns = 5;
  c.anchor_q = Eigen::Quaterniond(2.0, 0.0, 0.0, 0.0);
  {
    RunOutputs out(d.string());
    out.addCovariance(7, c);
  }
  std::stringstream ss(slurp(d / "covariance.csv"));
  std::string header, row;
  std::getline(ss, header);
  std::getline(ss, row);
  const auto split = [](const std::string& s) {
    std::vector<std::string> f;
    std::stringstream in(s);
    for (std::string x; std::getline(in, x, ',');) f.push_back(x);
    return f;
  };
  const auto h = split(header), v = split(row);
  ASSERT_EQ(h.size(), 54u);
  ASSERT_EQ(v.size(), 54u);
  EXPECT_EQ(h[9], "cov_px_px");
  EXPECT_EQ(h[10], "cov_px_py");
  EXPECT_EQ(h[53], "cov_vz_vz");
  EXPECT_EQ(v[0], "7");
  EXPECT_EQ(v[1], "5");
  EXPECT_EQ(v[8], "1.000000000");  // anchor qw, normalized
  EXPECT_DOUBLE_EQ(std::stod(v[10]), c.P(0, 1));
  EXPECT_DOUBLE_EQ(std::stod(v[9 + 9]), c.P(1, 1));  // second row of the triangle starts after 9 entries
  EXPECT_DOUBLE_EQ(std::stod(v[53]), c.P(8, 8));
  fs::remove_all(d);
}
}  // namespace vins_estimator
