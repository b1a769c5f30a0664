// Statistics and the machine-readable line of the benchmark binaries (ft_bench, vins_backend_bench): one definition
// of median and p95 (linear between order statistics, numpy's default, as the Python tools compute them).
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace vins_core {

double mean(const std::vector<double>& v);               // 0 for an empty series
double quantile(std::vector<double> v, double q);        // q in [0, 1]; 0 for an empty series
struct SeriesStats {
  double mean = 0, median = 0, p95 = 0;
};
SeriesStats seriesStats(const std::vector<double>& v);

// Named per-frame series, kept in the order their names were first added (the rows of a benchmark's table).
class SeriesTable {
 public:
  void add(const std::string& name, double v);
  const std::vector<double>& operator[](const std::string& name) const;  // empty if never added
  const std::vector<std::string>& names() const { return names_; }

 private:
  std::vector<std::string> names_;
  std::map<std::string, std::vector<double>> series_;
};

// One JSON object on one line, keys in insertion order ("SUMMARY {...}" of ft_bench, read by vins-tools bench).
class JsonLine {
 public:
  JsonLine& add(const std::string& key, double v, const char* fmt = "%.4f");  // non-finite -> null
  JsonLine& add(const std::string& key, int v);
  JsonLine& add(const std::string& key, bool v);
  std::string str() const;

 private:
  std::vector<std::pair<std::string, std::string>> fields_;  // key, JSON text of the value
};

}  // namespace vins_core
