// Test support of the configuration loaders' gtests (TrackerConfig, EstimatorConfig): the repository's YAML with
// one substitution applied, and the check that a loader refuses it naming the file and the key. Included by gtests
// only (it needs gtest).
#pragma once

#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "vins_core/yaml_config.h"

namespace vins_core {
namespace testing {

inline std::string readText(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// `source` with the first match of `pattern` replaced, written to the gtest temp folder as `name`; its path.
inline std::string mutatedConfig(const std::string& source, const std::string& pattern, const std::string& replacement,
                                 const std::string& name) {
  const std::string text = readText(source);
  const std::string out =
      std::regex_replace(text, std::regex(pattern), replacement, std::regex_constants::format_first_only);
  EXPECT_NE(out, text) << "pattern did not match: " << pattern;
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << out;
  return path;
}

// load() must throw ConfigError naming `path` and `key`.
template <class Load>
void expectRefusal(Load load, const std::string& path, const std::string& key) {
  try {
    load();
    ADD_FAILURE() << "config " << path << " was accepted, expected a refusal naming " << key;
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find(key), std::string::npos) << msg;
  }
}

}  // namespace testing
}  // namespace vins_core
