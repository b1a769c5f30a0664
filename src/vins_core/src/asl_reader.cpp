#include "vins_core/asl_reader.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>

#include <opencv2/imgcodecs.hpp>

namespace vins_core {

std::vector<std::string> splitCsv(const std::string& line) {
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

namespace {
namespace fs = std::filesystem;

// Calls row(cells) for each data line of an ASL csv; a row that throws is reported with the file, line and `layout`.
template <class Row>
void readCsv(const fs::path& csv, const std::string& layout, Row row) {
  std::ifstream in(csv);
  if (!in) throw DatasetError("ASL folder: " + csv.string() + " is missing");
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() || line[0] == '#' || line.find_first_not_of(" \t\r") == std::string::npos) continue;
    try {
      row(splitCsv(line));
    } catch (const std::exception&) {
      throw DatasetError(csv.string() + ":" + std::to_string(n) + ": expected '" + layout + "', got '" + line + "'");
    }
  }
}

int64_t parseStamp(const std::string& s) {
  size_t pos = 0;
  const long long v = std::stoll(s, &pos);
  if (pos != s.size()) throw std::invalid_argument(s);
  return v;
}

// (stamp, image path) rows of one camera in stamp order.
std::vector<std::pair<int64_t, std::string>> readCam(const fs::path& cam) {
  const fs::path csv = cam / "data.csv";
  std::vector<std::pair<int64_t, std::string>> rows;
  readCsv(csv, "timestamp_ns,filename", [&](const std::vector<std::string>& c) {
    if (c.size() < 2) throw std::invalid_argument("columns");
    rows.emplace_back(parseStamp(c[0]), (cam / "data" / c[1]).string());
  });
  if (rows.empty()) throw DatasetError(csv.string() + " lists no images");
  std::sort(rows.begin(), rows.end());
  return rows;
}

}  // namespace

std::vector<ImuSample> loadAslImu(const std::string& csv) {
  std::vector<ImuSample> imu;
  readCsv(csv, "timestamp_ns,wx,wy,wz,ax,ay,az", [&](const std::vector<std::string>& c) {
    if (c.size() < 7) throw std::invalid_argument("columns");
    ImuSample s;
    s.t_ns = parseStamp(c[0]);
    s.gyr = Eigen::Vector3d(std::stod(c[1]), std::stod(c[2]), std::stod(c[3]));  // EuRoC: w then a
    s.acc = Eigen::Vector3d(std::stod(c[4]), std::stod(c[5]), std::stod(c[6]));
    imu.push_back(s);
  });
  std::stable_sort(imu.begin(), imu.end(), [](const ImuSample& a, const ImuSample& b) { return a.t_ns < b.t_ns; });
  return imu;
}

AslSequence loadAslSequence(const std::string& dir, int64_t tol) {
  fs::path root(dir);
  if (fs::is_directory(root / "mav0")) root /= "mav0";
  if (!fs::is_directory(root)) throw DatasetError("ASL folder " + dir + " does not exist");
  AslSequence seq;
  seq.root = root.string();
  const auto cam0 = readCam(root / "cam0");
  const auto cam1 = readCam(root / "cam1");
  // One pass over both sorted lists; a right row older than the tolerance can no longer pair (EuRoC lists a few
  // cam1-only stamps). A pair with a missing image file is left out and its files listed; unpaired rows may miss
  // theirs (the real excerpt lists a cam1 image it does not ship).
  size_t j = 0;
  for (const auto& [t0, left] : cam0) {
    while (j < cam1.size() && cam1[j].first < t0 - tol) ++j;
    if (j >= cam1.size() || std::llabs(cam1[j].first - t0) > tol) continue;
    const std::string& right = cam1[j++].second;
    bool complete = true;
    for (const std::string& f : {left, right})
      if (!fs::is_regular_file(f)) {
        seq.missing_images.push_back(f);
        complete = false;
      }
    if (complete) seq.frames.push_back({t0, left, right});
  }
  seq.unpaired_rows = static_cast<int>(cam0.size() + cam1.size() - 2 * seq.frames.size());
  seq.imu_csv = (root / "imu0" / "data.csv").string();
  seq.has_imu_csv = fs::is_regular_file(seq.imu_csv);
  if (seq.has_imu_csv) seq.imu = loadAslImu(seq.imu_csv);
  return seq;
}

cv::Mat loadGray(const std::string& path) {
  cv::Mat img = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (img.empty()) throw DatasetError(path + ": cannot read image");
  return img;
}

}  // namespace vins_core
