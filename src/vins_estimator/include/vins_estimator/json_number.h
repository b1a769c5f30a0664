// A number for the JSON-lines outputs (init_log.jsonl, events.jsonl, summary.json). JSON has no NaN/inf: those
// become null, so that every line stays parseable.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>

namespace vins_estimator {

inline std::string jsonNumber(double v, const char* fmt = "%.9g") {
  if (!std::isfinite(v)) return "null";
  char buf[48];
  std::snprintf(buf, sizeof(buf), fmt, v);
  return buf;
}

}  // namespace vins_estimator
