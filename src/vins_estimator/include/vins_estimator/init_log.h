// One initialization attempt (paper 2.3 diagnostics): why it waited, failed or succeeded. Written one JSON object
// per line as init_log.jsonl (docs/architecture.md).
#pragma once

#include <cstdint>
#include <string>

namespace vins_estimator {

enum class InitResult { kWaiting, kFailed, kSuccess };

struct InitAttempt {
  int64_t stamp_ns = 0;
  double t_since_first_s = 0.0;   // since the first frame of this (re)initialization
  InitResult result = InitResult::kWaiting;
  std::string reason;
  int num_features = 0;           // features seen in the newest frame
  double parallax_px = 0.0;       // average parallax of the newest frame [px]
  int pnp_inliers = 0;            // smallest PnP-RANSAC inlier count over the window frames
  double gravity_error = 0.0;     // | |g_est| - g_norm | [m/s^2]
  double residual = 0.0;          // RMS of the whitened eq. 36 residuals (1 = as noisy as modelled)
};

std::string toString(InitResult r);  // "waiting" | "failed" | "success"
std::string toJson(const InitAttempt& a);  // one line, no trailing newline

}  // namespace vins_estimator
