// The one ASL reader (asl_reader.h) and the offline runner's AslSource (dataset_source.h) on small hand-made
// folders: stereo pairing within the tolerance, rows without a partner or an image counted, the IMU in stamp order,
// and refusals that name the file and line.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "vins_core/asl_reader.h"
#include "vins_core/dataset_source.h"

using namespace vins_core;
namespace fs = std::filesystem;

namespace {

// A folder DIR/mav0 with cam0, cam1 (rows: stamp -> image written unless listed in `absent`) and optional imu0.
class AslFolder {
 public:
  explicit AslFolder(const std::string& name) : root_(fs::temp_directory_path() / ("vins_core_asl_" + name)) {
    fs::remove_all(root_);
    fs::create_directories(root_ / "mav0");
  }
  ~AslFolder() { fs::remove_all(root_); }
  void camera(const std::string& cam, const std::vector<int64_t>& stamps, const std::vector<int64_t>& absent = {}) {
    const fs::path dir = root_ / "mav0" / cam;
    fs::create_directories(dir / "data");
    std::ofstream csv(dir / "data.csv");
    csv << "#timestamp [ns],filename\n";
    for (int64_t t : stamps) {
      csv << t << "," << t << ".png\n";
      if (std::find(absent.begin(), absent.end(), t) == absent.end())
        cv::imwrite((dir / "data" / (std::to_string(t) + ".png")).string(), cv::Mat(4, 6, CV_8UC1, cv::Scalar(9)));
    }
  }
  void imu(const std::string& text) {
    fs::create_directories(root_ / "mav0" / "imu0");
    std::ofstream(root_ / "mav0" / "imu0" / "data.csv") << text;
  }
  std::string path() const { return root_.string(); }

 private:
  fs::path root_;
};

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const DatasetError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(AslReader, PairsWithinTheToleranceAndCountsWhatCannotBePaired) {
  AslFolder d("pairs");
  // 1000 pairs exactly, 2000 within 2 ms, 2500 is cam1-only, 3000 has no cam1 partner, 4000's left image is absent.
  d.camera("cam0", {1000'000'000, 2000'000'000, 3000'000'000, 4000'000'000}, {4000'000'000});
  d.camera("cam1", {1000'000'000, 2002'000'000, 2500'000'000, 4000'000'000});
  d.imu("#t,wx,wy,wz,ax,ay,az\n2000,0,0,1,0,0,9.8\n1000,0,0,0,0,0,9.8\n");
  const AslSequence s = loadAslSequence(d.path(), 3'000'000);
  ASSERT_EQ(s.frames.size(), 2u);
  EXPECT_EQ(s.frames[0].stamp_ns, 1000'000'000);
  EXPECT_EQ(s.frames[1].stamp_ns, 2000'000'000);
  EXPECT_NE(s.frames[1].right_path.find("2002000000.png"), std::string::npos);
  ASSERT_EQ(s.missing_images.size(), 1u);
  // cam0: 3000 unpaired; cam1: 2500 and 4000 unpaired; plus the missing image.
  EXPECT_EQ(s.unpaired_rows, 4);
  ASSERT_TRUE(s.has_imu_csv);
  ASSERT_EQ(s.imu.size(), 2u);
  EXPECT_EQ(s.imu[0].t_ns, 1000);  // sorted by stamp
  EXPECT_DOUBLE_EQ(s.imu[1].gyr.z(), 1.0);  // EuRoC order: w then a
  EXPECT_DOUBLE_EQ(s.imu[1].acc.z(), 9.8);
  EXPECT_EQ(loadGray(s.frames[0].left_path).cols, 6);
}

TEST(AslReader, RefusalsNameTheFileAndLine) {
  EXPECT_NE(errorOf([] { loadAslSequence("/nonexistent/asl"); }).find("/nonexistent/asl does not exist"),
            std::string::npos);
  AslFolder d("bad");
  d.camera("cam0", {1000});
  EXPECT_NE(errorOf([&] { loadAslSequence(d.path()); }).find("cam1/data.csv is missing"), std::string::npos);
  d.camera("cam1", {1000});
  d.imu("1000,0,0,0,0,0,9.8\n1005,0,0,x,0,0,9.8\n");
  const std::string e = errorOf([&] { loadAslSequence(d.path()); });
  EXPECT_NE(e.find("imu0/data.csv:2: expected 'timestamp_ns,wx,wy,wz,ax,ay,az'"), std::string::npos) << e;
  EXPECT_NE(errorOf([] { loadGray("/nonexistent.png"); }).find("/nonexistent.png: cannot read image"),
            std::string::npos);
}

TEST(AslSource, RefusesAFolderWithoutImuAndChecksTheImageSize) {
  AslFolder d("source");
  d.camera("cam0", {1000'000'000});
  d.camera("cam1", {1000'000'000});
  InputSpec spec;
  spec.cam0.width = spec.cam1.width = 6;
  spec.cam0.height = spec.cam1.height = 4;
  spec.config_file = "cfg.yaml";
  EXPECT_NE(errorOf([&] { AslSource(d.path(), spec); }).find("imu0/data.csv is missing"), std::string::npos);
  d.imu("900000000,0,0,0,0,0,9.8\n1050000000,0,0,0,0,0,9.8\n");
  int imu = 0, pairs = 0;
  AslSource src(d.path(), spec);
  Sink sink;
  sink.imu = [&](int64_t, const Eigen::Vector3d&, const Eigen::Vector3d&) { ++imu; };
  sink.stereo = [&](int64_t t, const cv::Mat& l, const cv::Mat&) { pairs += t == 1000'000'000 && l.cols == 6; };
  sink.skipped = [](const std::string&, const std::string&) { FAIL(); };
  src.run(sink);
  EXPECT_EQ(imu, 2);
  EXPECT_EQ(pairs, 1);
  spec.cam0.width = 8;
  EXPECT_NE(errorOf([&] { AslSource(d.path(), spec); }).find("image is 6x4 but the configuration cfg.yaml says 8x4"),
            std::string::npos);
}
