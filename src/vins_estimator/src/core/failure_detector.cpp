#include "vins_estimator/failure_detector.h"

#include <cmath>
#include <sstream>

namespace vins_estimator {

std::string detectFailure(const FailureCheckInput& in, const EstimatorConfig& cfg) {
  std::ostringstream s;
  if (!in.state_finite) return "non-finite state after the solve";
  if (in.tracked < cfg.min_tracked_features) {
    s << "too few tracked features after the solve (" << in.tracked << " < " << cfg.min_tracked_features
      << "; the rest failed the depth and reprojection checks)";
    return s.str();
  }
  if (in.b_a.norm() > cfg.max_bias_acc) {
    s << "accelerometer bias " << in.b_a.norm() << " m/s^2 beyond " << cfg.max_bias_acc;
    return s.str();
  }
  if (in.b_g.norm() > cfg.max_bias_gyr) {
    s << "gyro bias " << in.b_g.norm() << " rad/s beyond " << cfg.max_bias_gyr;
    return s.str();
  }
  if (in.has_previous) {
    const double dp = (in.p_now - in.p_prev).norm();
    if (dp > cfg.max_position_jump) {
      s << "position jump of " << dp << " m between updates (> " << cfg.max_position_jump << ")";
      return s.str();
    }
    const double dq = in.q_prev.angularDistance(in.q_now) * 180.0 / M_PI;
    if (dq > cfg.max_rotation_jump_deg) {
      s << "rotation jump of " << dq << " deg between updates (> " << cfg.max_rotation_jump_deg << ")";
      return s.str();
    }
  }
  return "";
}

}  // namespace vins_estimator
