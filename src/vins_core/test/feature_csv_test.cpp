// The external-features reader (vins_offline --features): undistortion with the configured cameras, left/right
// pairing by id and stamp, velocities and track counts, and refusals that name the file and line.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "vins_core/camera_model.h"
#include "vins_core/feature_csv.h"
#include "vins_core/yaml_config.h"

using vins_core::DatasetError;
using vins_core::loadFeatureCsv;

namespace {

namespace fs = std::filesystem;
const std::string kConfig = std::string(VINS_SOURCE_DIR) + "/config/euroc/euroc_stereo_imu.yaml";

vins_core::StereoCalib eurocCalib() { return vins_core::loadStereoCalib(vins_core::YamlConfig(kConfig)); }

fs::path makeDir(const std::string& name, const std::string& features, const std::string& imu) {
  const fs::path d = fs::path(::testing::TempDir()) / name;
  fs::remove_all(d);
  fs::create_directories(d / "imu0");
  std::ofstream(d / "features.csv") << features;
  std::ofstream(d / "imu0" / "data.csv") << imu;
  return d;
}

const std::string kImu =
    "#timestamp [ns],wx,wy,wz,ax,ay,az\n"
    "900000000,0.1,0.2,0.3,0.0,0.0,9.81\n"
    "1000000000,0.1,0.2,0.3,0.0,0.0,9.81\n";

void expectError(const fs::path& d, const std::string& must_contain) {
  const auto calib = eurocCalib();
  try {
    loadFeatureCsv(d.string(), calib);
    FAIL() << "accepted; expected an error containing " << must_contain;
  } catch (const DatasetError& e) {
    EXPECT_NE(std::string(e.what()).find(must_contain), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(FeatureCsv, UndistortsPairsAndTracks) {
  const auto calib = eurocCalib();
  const auto cam0 = vins_core::makeCameraModel(calib.cam0);
  const auto cam1 = vins_core::makeCameraModel(calib.cam1);
  // Pixels of known normalized points through the EuRoC radtan models.
  const Eigen::Vector2d a0 = cam0->projectNormalized({0.10, -0.05}), a1 = cam0->projectNormalized({0.12, -0.05});
  const Eigen::Vector2d r0 = cam1->projectNormalized({-0.02, -0.05});
  const Eigen::Vector2d b0 = cam0->projectNormalized({-0.30, 0.20});
  std::ostringstream f;
  f.precision(12);
  f << "#timestamp_ns,camera,id,u,v\n";
  // Rows out of order on purpose; the right stamp is 1 ms off the left one (within the 3 ms tolerance).
  f << "1000000000,0,7," << a0.x() << "," << a0.y() << "\n";
  f << "1001000000,1,7," << r0.x() << "," << r0.y() << "\n";
  f << "1050000000,0,7," << a1.x() << "," << a1.y() << "\n";
  f << "1050000000,0,9," << b0.x() << "," << b0.y() << "\n";
  f << "1000000000,1,8,100,100\n";   // right only: unused
  f << "2000000000,1,7,100,100\n";   // no left frame near: unpaired
  const fs::path d = makeDir("fcsv_ok", f.str(), kImu);
  const auto data = loadFeatureCsv(d.string(), calib);
  ASSERT_EQ(data.frames.size(), 2u);
  EXPECT_EQ(data.rows, 6);
  EXPECT_EQ(data.right_only, 1);
  EXPECT_EQ(data.right_unpaired, 1);
  EXPECT_EQ(data.imu.size(), 2u);
  EXPECT_NEAR(data.imu[0].gyr.z(), 0.3, 1e-12);  // gyro columns first (EuRoC)
  EXPECT_NEAR(data.imu[0].acc.z(), 9.81, 1e-12);

  const auto& p = data.frames[0].features.at(0);
  EXPECT_EQ(data.frames[0].stamp_ns, 1000000000);
  EXPECT_EQ(p.id, 7);
  EXPECT_NEAR(p.left_norm.x(), 0.10, 1e-7);
  EXPECT_NEAR(p.left_norm.y(), -0.05, 1e-7);
  ASSERT_TRUE(p.has_right);
  EXPECT_NEAR(p.right_norm.x(), -0.02, 1e-7);
  EXPECT_EQ(p.track_count, 1);

  ASSERT_EQ(data.frames[1].features.size(), 2u);
  const auto& q = data.frames[1].features[0];
  EXPECT_EQ(q.id, 7);
  EXPECT_FALSE(q.has_right);
  EXPECT_EQ(q.track_count, 2);
  EXPECT_NEAR(q.left_velocity.x(), 0.02 / 0.05, 1e-5);  // normalized-plane velocity [1/s]
  EXPECT_EQ(data.frames[1].features[1].track_count, 1);
}

TEST(FeatureCsv, RefusesBadInputNamingFileAndLine) {
  expectError(makeDir("fcsv_cols", "#h\n1000,0,1,2\n", kImu), "features.csv:2");
  expectError(makeDir("fcsv_cam", "#h\n1000,2,1,2,3\n", kImu), "features.csv:2");
  expectError(makeDir("fcsv_num", "#h\n1000,0,1,2x,3\n", kImu), "features.csv:2");
  expectError(makeDir("fcsv_empty", "#h\n", kImu), "holds no observation");
  expectError(makeDir("fcsv_imu", "#h\n1000,0,1,2,3\n", "#h\n1,2,3\n"), "imu0/data.csv:2");
  expectError(makeDir("fcsv_right", "#h\n1000,1,1,2,3\n", kImu), "no left-camera");
  const fs::path missing = makeDir("fcsv_missing", "", kImu);
  fs::remove(missing / "features.csv");
  expectError(missing, "features.csv is missing");
  expectError(fs::path(::testing::TempDir()) / "fcsv_nonexistent", "does not exist");
}
