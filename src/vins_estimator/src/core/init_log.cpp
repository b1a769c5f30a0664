#include "vins_estimator/init_log.h"

#include "vins_core/json_format.h"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace vins_estimator {

std::string toString(InitResult r) {
  switch (r) {
    case InitResult::kWaiting: return "waiting";
    case InitResult::kFailed: return "failed";
    case InitResult::kSuccess: return "success";
  }
  return "unknown";
}

namespace {
std::string num(double v) { return vins_core::jsonNumber(v, "%.6g"); }
}  // namespace

std::string toJson(const InitAttempt& a) {
  std::ostringstream o;
  o << "{\"stamp_ns\": " << a.stamp_ns << ", \"t_since_first_s\": " << num(a.t_since_first_s)
    << ", \"result\": \"" << toString(a.result) << "\", \"reason\": \"" << vins_core::jsonEscape(a.reason)
    << "\", \"num_features\": " << a.num_features << ", \"parallax_px\": " << num(a.parallax_px)
    << ", \"pnp_inliers\": " << a.pnp_inliers << ", \"gravity_error\": " << num(a.gravity_error)
    << ", \"residual\": " << num(a.residual) << "}";
  return o.str();
}

}  // namespace vins_estimator
