#include "vins_core/bench_stats.h"

#include <algorithm>

#include "vins_core/json_format.h"

namespace vins_core {

double mean(const std::vector<double>& v) {
  if (v.empty()) return 0.0;
  double s = 0;
  for (double x : v) s += x;
  return s / v.size();
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const size_t i = static_cast<size_t>(pos);
  const double f = pos - i;
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

SeriesStats seriesStats(const std::vector<double>& v) {
  SeriesStats s;
  s.mean = mean(v);
  s.median = quantile(v, 0.5);
  s.p95 = quantile(v, 0.95);
  return s;
}

void SeriesTable::add(const std::string& name, double v) {
  auto it = series_.find(name);
  if (it == series_.end()) {
    names_.push_back(name);
    it = series_.emplace(name, std::vector<double>()).first;
  }
  it->second.push_back(v);
}

const std::vector<double>& SeriesTable::operator[](const std::string& name) const {
  static const std::vector<double> kNone;
  const auto it = series_.find(name);
  return it == series_.end() ? kNone : it->second;
}

JsonLine& JsonLine::add(const std::string& key, double v, const char* fmt) {
  fields_.emplace_back(key, jsonNumber(v, fmt));
  return *this;
}

JsonLine& JsonLine::add(const std::string& key, int v) {
  fields_.emplace_back(key, std::to_string(v));
  return *this;
}

JsonLine& JsonLine::add(const std::string& key, bool v) {
  fields_.emplace_back(key, v ? "true" : "false");
  return *this;
}

std::string JsonLine::str() const {
  std::string out = "{";
  for (size_t i = 0; i < fields_.size(); ++i)
    out += (i ? ", \"" : "\"") + jsonEscape(fields_[i].first) + "\": " + fields_[i].second;
  return out + "}";
}

}  // namespace vins_core
