// Reader of the external-features layout (feature_csv.h).
#include "vins_core/feature_csv.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <unordered_map>

#include "vins_core/camera_model.h"

namespace vins_core {

namespace {

struct Row {
  int64_t t;
  int cam, id;
  double u, v;
};

bool blankOrComment(const std::string& line) {
  const size_t k = line.find_first_not_of(" \t\r");
  return k == std::string::npos || line[k] == '#';
}

// Whole-string numbers only: "12abc" is an error, not 12.
int64_t toInt64(const std::string& s) {
  size_t used = 0;
  const long long v = std::stoll(s, &used);
  if (used != s.size()) throw std::invalid_argument(s);
  return v;
}
double toDouble(const std::string& s) {
  size_t used = 0;
  const double v = std::stod(s, &used);
  if (used != s.size() || !std::isfinite(v)) throw std::invalid_argument(s);
  return v;
}

std::vector<Row> readRows(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw DatasetError("features: " + path + " is missing");
  std::vector<Row> rows;
  std::string line;
  long n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (blankOrComment(line)) continue;
    const auto c = splitCsv(line);
    Row r;
    try {
      if (c.size() != 5) throw std::invalid_argument("columns");
      r = {toInt64(c[0]), static_cast<int>(toInt64(c[1])), static_cast<int>(toInt64(c[2])), toDouble(c[3]),
           toDouble(c[4])};
      if (r.cam != 0 && r.cam != 1) throw std::invalid_argument("camera");
      if (r.id < 0) throw std::invalid_argument("id");
    } catch (const std::exception&) {
      throw DatasetError(path + ":" + std::to_string(n) +
                            ": expected 'timestamp_ns,camera(0|1),id(>=0),u,v', got '" + line + "'");
    }
    rows.push_back(r);
  }
  if (rows.empty()) throw DatasetError("features: " + path + " holds no observation");
  return rows;
}

}  // namespace

FeatureCsvData loadFeatureCsv(const std::string& dir, const StereoCalib& calib, int64_t pair_tolerance_ns) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(dir)) throw DatasetError("features folder " + dir + " does not exist");
  FeatureCsvData out;
  std::vector<Row> rows = readRows((fs::path(dir) / "features.csv").string());
  out.imu = loadAslImu((fs::path(dir) / "imu0" / "data.csv").string());
  if (out.imu.empty()) throw DatasetError("features: " + dir + "/imu0/data.csv holds no IMU sample");
  out.rows = static_cast<long>(rows.size());
  std::stable_sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) {
    return a.t != b.t ? a.t < b.t : a.cam != b.cam ? a.cam < b.cam : a.id < b.id;
  });

  // Left stamps define the frames; right rows join the left frame nearest in time within the tolerance.
  std::map<int64_t, std::map<int, Eigen::Vector2d>> left, right;
  for (const Row& r : rows) {
    auto& obs = (r.cam == 0 ? left : right)[r.t];
    if (!obs.emplace(r.id, Eigen::Vector2d(r.u, r.v)).second) ++out.duplicates;
  }
  const auto cam0 = makeCameraModel(calib.cam0);
  const auto cam1 = makeCameraModel(calib.cam1);
  std::map<int64_t, std::map<int, Eigen::Vector2d>> right_of;  // right observations by left frame stamp
  for (const auto& [t, obs] : right) {
    auto it = left.lower_bound(t - pair_tolerance_ns);
    if (it == left.end() || std::llabs(it->first - t) > pair_tolerance_ns) {
      out.right_unpaired += static_cast<long>(obs.size());
      continue;
    }
    for (const auto& kv : obs)
      if (!right_of[it->first].insert(kv).second) ++out.duplicates;
  }

  std::unordered_map<int, std::pair<Eigen::Vector3d, int>> prev;  // id -> (left normalized, track count)
  int64_t prev_t = 0;
  for (const auto& [t, obs] : left) {
    FeatureFrame f;
    f.stamp_ns = t;
    const auto rit = right_of.find(t);
    const std::map<int, Eigen::Vector2d>* r = rit == right_of.end() ? nullptr : &rit->second;
    std::unordered_map<int, std::pair<Eigen::Vector3d, int>> now;
    const double dt = (t - prev_t) * 1e-9;
    for (const auto& [id, uv] : obs) {
      FeaturePoint p;
      p.id = id;
      p.left_uv = uv;
      if (!cam0->liftNormalized(uv, &p.left_norm)) {
        ++out.not_liftable;
        continue;
      }
      if (r) {
        const auto m = r->find(id);
        if (m != r->end()) {
          p.right_uv = m->second;
          p.has_right = cam1->liftNormalized(m->second, &p.right_norm);
          if (!p.has_right) ++out.not_liftable;
        }
      }
      const auto pv = prev.find(id);
      if (pv != prev.end()) {
        p.left_velocity = (p.left_norm - pv->second.first).head<2>() / dt;  // normalized-plane velocity [1/s]
        p.track_count = pv->second.second + 1;
      }
      now[id] = {p.left_norm, p.track_count};
      f.features.push_back(p);
    }
    if (r)
      for (const auto& kv : *r)
        if (!obs.count(kv.first)) ++out.right_only;
    prev.swap(now);
    prev_t = t;
    out.frames.push_back(std::move(f));
  }
  if (out.frames.empty()) throw DatasetError("features: " + dir + "/features.csv has no left-camera (0) row");
  return out;
}

}  // namespace vins_core
