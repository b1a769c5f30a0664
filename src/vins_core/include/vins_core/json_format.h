// Numbers and strings for the JSON outputs (init_log.jsonl, events.jsonl, summary.json), written by hand (one line
// per record). JSON has no NaN/inf: those become null, so that every line stays parseable.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>

namespace vins_core {

inline std::string jsonNumber(double v, const char* fmt = "%.9g") {
  if (!std::isfinite(v)) return "null";
  char buf[48];
  std::snprintf(buf, sizeof(buf), fmt, v);
  return buf;
}

// The body of a JSON string (quotes, backslashes and control characters escaped).
inline std::string jsonEscape(const std::string& s) {
  std::string out;
  out.reserve(s.size() + 2);
  for (const char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof(buf), "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out;
}

}  // namespace vins_core
