#include "vins_core/yaml_config.h"

#include <Eigen/Dense>
#include <cmath>
#include <sstream>

namespace vins_core {

YamlConfig::YamlConfig(const std::string& path) : path_(path) {
  try {
    root_ = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ConfigError(path + ": cannot open configuration file");
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": not valid YAML: " + e.what());
  }
  if (!root_.IsMap()) throw ConfigError(path + ": top level must be a mapping of keys");
}

void YamlConfig::fail(const std::string& key, const std::string& what) const {
  throw ConfigError(path_ + ": key '" + key + "': " + what);
}

YAML::Node YamlConfig::node(const std::string& key) const {
  YAML::Node cur = YAML::Clone(root_);
  std::stringstream ss(key);
  std::string part, walked;
  while (std::getline(ss, part, '.')) {
    walked += (walked.empty() ? "" : ".") + part;
    if (!cur.IsMap() || !cur[part]) fail(walked, "missing");
    cur = cur[part];
  }
  if (cur.IsNull()) fail(key, "has no value");
  return cur;
}

bool YamlConfig::has(const std::string& key) const {
  YAML::Node cur = YAML::Clone(root_);
  std::stringstream ss(key);
  std::string part;
  while (std::getline(ss, part, '.')) {
    if (!cur.IsMap() || !cur[part]) return false;
    cur = cur[part];
  }
  return true;
}

double YamlConfig::getDouble(const std::string& key) const {
  YAML::Node n = node(key);
  if (!n.IsScalar()) fail(key, "expected a number");
  double v;
  if (!YAML::convert<double>::decode(n, v) || !std::isfinite(v))
    fail(key, "expected a finite number, got '" + n.Scalar() + "'");
  return v;
}

namespace {
// The scalar at `key` as a T, or ConfigError "expected <what>, got '...'".
template <class T>
T decodeScalar(const YamlConfig& cfg, const std::string& key, const YAML::Node& n, const char* what) {
  T v;
  if (!n.IsScalar() || !YAML::convert<T>::decode(n, v))
    cfg.fail(key, std::string("expected ") + what + ", got '" + (n.IsScalar() ? n.Scalar() : std::string("a non-scalar")) +
                      "'");
  return v;
}
}  // namespace

int YamlConfig::getInt(const std::string& key) const { return decodeScalar<int>(*this, key, node(key), "an integer"); }

bool YamlConfig::getBool(const std::string& key) const {
  return decodeScalar<bool>(*this, key, node(key), "true or false");
}

std::string YamlConfig::getString(const std::string& key) const {
  YAML::Node n = node(key);
  if (!n.IsScalar()) fail(key, "expected a string");
  return n.Scalar();
}

std::vector<double> YamlConfig::getDoubles(const std::string& key, size_t expected_size) const {
  YAML::Node n = node(key);
  if (!n.IsSequence()) fail(key, "expected a list of " + std::to_string(expected_size) + " numbers");
  if (n.size() != expected_size)
    fail(key, "expected " + std::to_string(expected_size) + " numbers, got " + std::to_string(n.size()));
  std::vector<double> out;
  for (size_t i = 0; i < n.size(); ++i) {
    double v;
    if (!n[i].IsScalar() || !YAML::convert<double>::decode(n[i], v) || !std::isfinite(v))
      fail(key, "element " + std::to_string(i) + " is not a finite number");
    out.push_back(v);
  }
  return out;
}

Eigen::Matrix4d YamlConfig::getTransform(const std::string& key) const {
  const std::vector<double> d = getDoubles(key, 16);
  Eigen::Matrix4d T;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T(r, c) = d[4 * r + c];
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const double orth_err = (R * R.transpose() - Eigen::Matrix3d::Identity()).norm();
  if (orth_err > 1e-5 || R.determinant() < 0.0) {
    std::ostringstream os;
    os << "rotation is not orthonormal with det +1 (|R R^T - I| = " << orth_err << ", det = " << R.determinant()
       << ")";
    fail(key, os.str());
  }
  if ((T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9) fail(key, "last row must be 0 0 0 1");
  // Re-orthonormalize so downstream code works with an exact rotation.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  T.topLeftCorner<3, 3>() = svd.matrixU() * svd.matrixV().transpose();
  return T;
}

double YamlConfig::getPositive(const std::string& key) const {
  const double v = getDouble(key);
  if (!(v > 0.0)) fail(key, "must be > 0, got " + std::to_string(v));
  return v;
}

double YamlConfig::getNonNegative(const std::string& key) const {
  const double v = getDouble(key);
  if (v < 0.0) fail(key, "must be >= 0, got " + std::to_string(v));
  return v;
}

int YamlConfig::getPositiveInt(const std::string& key) const {
  const int v = getInt(key);
  if (v <= 0) fail(key, "must be a positive integer, got " + std::to_string(v));
  return v;
}

void YamlConfig::rejectUnknownKeys(const std::string& section, const std::set<std::string>& allowed) const {
  YAML::Node n = section.empty() ? root_ : node(section);
  if (!n.IsMap()) fail(section, "expected a mapping of keys");
  for (const auto& kv : n) {
    const std::string k = kv.first.as<std::string>();
    if (!allowed.count(k)) fail(section.empty() ? k : section + "." + k, "unknown key (misspelled?)");
  }
}

}  // namespace vins_core
