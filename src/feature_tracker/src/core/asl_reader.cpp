#include "feature_tracker/asl_reader.h"

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>
#include <sys/stat.h>

#include <opencv2/imgcodecs.hpp>

namespace feature_tracker {

namespace {
bool exists(const std::string& p) {
  struct stat s;
  return ::stat(p.c_str(), &s) == 0;
}

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string f;
  while (std::getline(ss, f, ',')) {
    f.erase(0, f.find_first_not_of(" \t\r"));
    f.erase(f.find_last_not_of(" \t\r") + 1);
    out.push_back(f);
  }
  return out;
}

int64_t parseStamp(const std::string& s, const std::string& file, int line) {
  try {
    size_t pos = 0;
    const long long v = std::stoll(s, &pos);
    if (pos != s.size()) throw std::invalid_argument(s);
    return v;
  } catch (const std::exception&) {
    throw AslError(file + ":" + std::to_string(line) + ": bad timestamp '" + s + "'");
  }
}

// stamp -> image path, for rows whose image exists.
std::map<int64_t, std::string> readCam(const std::string& cam_dir, int* missing) {
  const std::string csv = cam_dir + "/data.csv";
  std::ifstream f(csv);
  if (!f) throw AslError(csv + ": cannot open");
  std::map<int64_t, std::string> out;
  std::string line;
  int n = 0;
  while (std::getline(f, line)) {
    ++n;
    if (line.empty() || line[0] == '#') continue;
    const auto fields = splitCsv(line);
    if (fields.size() < 2) throw AslError(csv + ":" + std::to_string(n) + ": expected 'timestamp,filename'");
    const int64_t t = parseStamp(fields[0], csv, n);
    const std::string path = cam_dir + "/data/" + fields[1];
    if (!exists(path)) {
      ++*missing;
      continue;
    }
    out[t] = path;
  }
  return out;
}
}  // namespace

AslSequence loadAslSequence(const std::string& dir_in, int64_t tol) {
  AslSequence seq;
  std::string dir = dir_in;
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  if (exists(dir + "/mav0/cam0")) dir += "/mav0";
  if (!exists(dir + "/cam0/data.csv")) throw AslError(dir_in + ": no mav0/cam0/data.csv (not an ASL folder)");
  seq.root = dir;
  int missing = 0;
  const auto left = readCam(dir + "/cam0", &missing);
  const auto right = readCam(dir + "/cam1", &missing);
  seq.unpaired_rows = missing;
  for (const auto& [t, path] : left) {
    // Nearest right stamp within tolerance.
    auto it = right.lower_bound(t - tol);
    if (it == right.end() || std::llabs(it->first - t) > tol) {
      ++seq.unpaired_rows;
      continue;
    }
    auto best = it;
    for (auto j = it; j != right.end() && j->first <= t + tol; ++j)
      if (std::llabs(j->first - t) < std::llabs(best->first - t)) best = j;
    seq.frames.push_back({t, path, best->second});
  }
  seq.unpaired_rows += static_cast<int>(right.size()) - static_cast<int>(seq.frames.size());
  const std::string imu_csv = dir + "/imu0/data.csv";
  std::ifstream f(imu_csv);
  if (f) {
    std::string line;
    int n = 0;
    while (std::getline(f, line)) {
      ++n;
      if (line.empty() || line[0] == '#') continue;
      const auto v = splitCsv(line);
      if (v.size() < 7) throw AslError(imu_csv + ":" + std::to_string(n) + ": expected 7 columns");
      AslImuSample s;
      s.t_ns = parseStamp(v[0], imu_csv, n);
      try {
        s.gyro = Eigen::Vector3d(std::stod(v[1]), std::stod(v[2]), std::stod(v[3]));
        s.acc = Eigen::Vector3d(std::stod(v[4]), std::stod(v[5]), std::stod(v[6]));
      } catch (const std::exception&) {
        throw AslError(imu_csv + ":" + std::to_string(n) + ": bad number");
      }
      seq.imu.push_back(s);
    }
  }
  return seq;
}

cv::Mat loadGray(const std::string& path) {
  cv::Mat img = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (img.empty()) throw AslError(path + ": cannot read image");
  return img;
}

}  // namespace feature_tracker
