// Failure detection (issue 5): each cause - too few tracked features, biases beyond the config's bounds, position
// and rotation jumps between updates, a non-finite state - is reported with its numbers; a healthy update is not.
#include <gtest/gtest.h>

#include <cmath>

#include "vins_estimator/failure_detector.h"

using namespace vins_estimator;

namespace {

EstimatorConfig bounds() {
  EstimatorConfig c;  // the defaults equal config/euroc/euroc_stereo_imu.yaml
  c.min_tracked_features = 10;
  c.max_bias_acc = 2.0;
  c.max_bias_gyr = 0.5;
  c.max_position_jump = 5.0;
  c.max_rotation_jump_deg = 50.0;
  return c;
}

FailureCheckInput healthy() {
  FailureCheckInput in;
  in.tracked = 120;
  in.b_a = Eigen::Vector3d(0.1, -0.2, 0.05);
  in.b_g = Eigen::Vector3d(0.002, 0.001, -0.003);
  in.has_previous = true;
  in.p_prev = Eigen::Vector3d(1, 2, 3);
  in.p_now = Eigen::Vector3d(1.05, 2.0, 3.0);
  in.q_now = Eigen::Quaterniond(Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitZ()));
  return in;
}

void expectCause(const FailureCheckInput& in, const std::string& text) {
  const std::string why = detectFailure(in, bounds());
  EXPECT_NE(why.find(text), std::string::npos) << "got '" << why << "', expected '" << text << "'";
}

}  // namespace

TEST(FailureDetector, HealthyUpdatePasses) { EXPECT_EQ(detectFailure(healthy(), bounds()), ""); }

TEST(FailureDetector, EachCauseIsNamedWithItsNumbers) {
  FailureCheckInput in = healthy();
  in.tracked = 9;
  expectCause(in, "too few tracked features after the solve (9 < 10; the rest failed the depth and reprojection "
                  "checks)");
  in = healthy();
  in.tracked = 10;  // at the bound: still fine
  EXPECT_EQ(detectFailure(in, bounds()), "");

  in = healthy();
  in.b_a = Eigen::Vector3d(1.2, 1.6, 0.0);  // |b_a| = 2.0: at the bound
  EXPECT_EQ(detectFailure(in, bounds()), "");
  in.b_a = Eigen::Vector3d(1.2, 1.7, 0.0);
  expectCause(in, "accelerometer bias 2.08");
  in = healthy();
  in.b_g = Eigen::Vector3d(0.0, 0.6, 0.0);
  expectCause(in, "gyro bias 0.6 rad/s beyond 0.5");

  in = healthy();
  in.p_now = in.p_prev + Eigen::Vector3d(3.0, 4.5, 0.0);  // 5.41 m
  expectCause(in, "position jump of 5.40");
  in.has_previous = false;  // first update after initialization: no jump check
  EXPECT_EQ(detectFailure(in, bounds()), "");

  in = healthy();
  in.q_now = Eigen::Quaterniond(Eigen::AngleAxisd(55.0 * M_PI / 180.0, Eigen::Vector3d(1, 1, 0).normalized()));
  expectCause(in, "rotation jump of 55 deg");
  in.q_now = Eigen::Quaterniond(Eigen::AngleAxisd(45.0 * M_PI / 180.0, Eigen::Vector3d(1, 1, 0).normalized()));
  EXPECT_EQ(detectFailure(in, bounds()), "");

  in = healthy();
  in.state_finite = false;
  in.tracked = 0;  // the non-finite state is the cause reported first
  expectCause(in, "non-finite state");
}
