// Strict YAML reading for the configuration loaders of both packages: every key required, types checked,
// unknown keys refused, every message naming the file and the full key (STYLE.md "one loader, one gate").
#pragma once

#include <Eigen/Core>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace vins_core {

// Thrown for any configuration problem; what() names the file and the key.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One YAML file opened for strict reading. Keys are addressed with dotted paths ("cam0.intrinsics").
class YamlConfig {
 public:
  explicit YamlConfig(const std::string& path);  // throws ConfigError if unreadable or not a mapping

  const std::string& path() const { return path_; }
  bool has(const std::string& key) const;

  double getDouble(const std::string& key) const;
  int getInt(const std::string& key) const;
  bool getBool(const std::string& key) const;
  std::string getString(const std::string& key) const;
  std::vector<double> getDoubles(const std::string& key, size_t expected_size) const;
  // A 4x4 row-major homogeneous transform whose rotation must be orthonormal with det +1.
  Eigen::Matrix4d getTransform(const std::string& key) const;

  // Range checks raising ConfigError with the key and the bound.
  double getPositive(const std::string& key) const;     // > 0
  double getNonNegative(const std::string& key) const;  // >= 0
  int getPositiveInt(const std::string& key) const;     // > 0

  // Refuse keys of the mapping at `section` ("" = top level) that are not in `allowed`.
  void rejectUnknownKeys(const std::string& section, const std::set<std::string>& allowed) const;

  [[noreturn]] void fail(const std::string& key, const std::string& what) const;

 private:
  YAML::Node node(const std::string& key) const;  // throws ConfigError naming the missing key
  std::string path_;
  YAML::Node root_;
};

}  // namespace vins_core
