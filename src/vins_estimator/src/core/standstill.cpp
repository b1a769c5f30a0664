#include "vins_estimator/standstill.h"

#include <algorithm>
#include <cmath>

#include "vins_estimator/factors/zero_velocity_factor.h"

namespace vins_estimator {

namespace {
constexpr int kMinCommonTracks = 20;  // as OpenVINS: fewer tracks say nothing about the image standing still
}

StandstillOptions standstillOptions(const EstimatorConfig& c) {
  StandstillOptions o;
  o.enabled = c.try_zupt;
  o.max_velocity = c.zupt_max_velocity;
  o.noise_multiplier = c.zupt_noise_multiplier;
  o.max_disparity_px = c.zupt_max_disparity;
  o.only_at_beginning = c.zupt_only_at_beginning;
  o.focal = c.focal();
  o.imu = c.imu;
  return o;
}

void StandstillDetector::clear() {
  prev_xy_.clear();
  disparity_px_ = -1.0;
  quiet_run_ = 0;
  moved_ = false;
}

// The larger of sum |w - b_g|^2 / sigma_g^2 and sum |a - mean a|^2 / sigma_a^2 over the samples, each per degree
// of freedom, with the discrete sigmas sigma = m * density * sqrt(rate). Pure noise gives about 1 / m^2; rotation
// raises the gyro term, a changing thrust the accelerometer spread. The accelerometer mean is left out, so neither
// the attitude estimate nor b_a enters the test.
double StandstillDetector::imuStatistic(const std::vector<vins_core::ImuSample>& imu,
                                        const Eigen::Vector3d& b_g) const {
  const int n = static_cast<int>(imu.size());
  if (n < 2) return INFINITY;
  const double sqrt_rate = std::sqrt(o_.imu.rate_hz);
  const double sg = o_.noise_multiplier * o_.imu.gyr_n * sqrt_rate, sa = o_.noise_multiplier * o_.imu.acc_n * sqrt_rate;
  Eigen::Vector3d mean_a = Eigen::Vector3d::Zero();
  for (const auto& m : imu) mean_a += m.acc;
  mean_a /= n;
  double chi2_g = 0.0, chi2_a = 0.0;
  for (const auto& m : imu) {
    chi2_g += (m.gyr - b_g).squaredNorm() / (sg * sg);
    chi2_a += (m.acc - mean_a).squaredNorm() / (sa * sa);
  }
  return std::max(chi2_g / (3.0 * n), chi2_a / (3.0 * (n - 1)));
}

bool StandstillDetector::update(const vins_core::FeatureFrame& frame, const std::vector<vins_core::ImuSample>& imu,
                                const NavState& prev, bool tracking) {
  double sum = 0.0;
  int common = 0;
  std::unordered_map<int, Eigen::Vector2d> xy;
  xy.reserve(frame.features.size());
  for (const auto& fp : frame.features) {
    const Eigen::Vector2d p = fp.left_norm.head<2>();
    xy[fp.id] = p;
    const auto it = prev_xy_.find(fp.id);
    if (it == prev_xy_.end()) continue;
    sum += (p - it->second).norm();
    ++common;
  }
  prev_xy_.swap(xy);
  disparity_px_ = common > 0 ? o_.focal * sum / common : -1.0;
  if (!o_.enabled || !tracking || (o_.only_at_beginning && moved_)) {
    quiet_run_ = 0;
    return false;
  }
  const bool quiet = common >= kMinCommonTracks && disparity_px_ < o_.max_disparity_px &&
                     prev.v.norm() < o_.max_velocity && imuStatistic(imu, prev.b_g) <= 1.0;
  quiet_run_ = quiet ? quiet_run_ + 1 : 0;
  if (!quiet) moved_ = true;
  return active();
}

StandstillWindow::StandstillWindow(int frames, const StandstillOptions& o)
    : o_(o), still_(frames, 0), sigma_v_(frames, 1.0), var_p_(frames, 1.0), var_th_(frames, 1.0) {}

void StandstillWindow::clear() { std::fill(still_.begin(), still_.end(), 0); }

// Over an interval of T seconds: the speed sigma is the accelerometer white noise integrated, acc_n sqrt(T) (the
// v part of eqs. 21-23's covariance), the position sigma that speed over T, the rotation sigma gyr_n sqrt(T); all
// times zupt_noise_multiplier.
void StandstillWindow::set(int k, bool still, double interval_s) {
  still_[k] = still && interval_s > 0.0;
  if (!still_[k]) return;
  const double m = o_.noise_multiplier, sq = std::sqrt(interval_s);
  sigma_v_[k] = m * o_.imu.acc_n * sq;
  var_p_[k] = std::pow(sigma_v_[k] * interval_s, 2);
  var_th_[k] = std::pow(m * o_.imu.gyr_n * sq, 2);
}

void StandstillWindow::dropOldest(int n) {
  for (int k = 0; k + 1 < n; ++k) {
    still_[k] = still_[k + 1];
    sigma_v_[k] = sigma_v_[k + 1];
    var_p_[k] = var_p_[k + 1];
    var_th_[k] = var_th_[k + 1];
  }
  still_[n - 1] = 0;
}

void StandstillWindow::dropSecondNewest(int n) {
  const int idx = n - 1;
  still_[idx - 1] = still_[idx - 1] && still_[idx];
  sigma_v_[idx - 1] = sigma_v_[idx];
  var_p_[idx - 1] += var_p_[idx];
  var_th_[idx - 1] += var_th_[idx];
  still_[idx] = 0;
}

void StandstillWindow::addResiduals(BaProblem* problem, SlidingWindow& w, int idx,
                                    std::vector<std::unique_ptr<ceres::CostFunction>>* owned) const {
  for (int k = 0; k <= idx; ++k) {
    if (!still_[k]) continue;
    owned->emplace_back(new ZeroVelocityFactor(sigma_v_[k]));
    problem->AddResidualBlock(owned->back().get(), nullptr, w.speedBias(k));
    if (k == 0) continue;
    owned->emplace_back(new ZeroMotionFactor(std::sqrt(var_p_[k]), std::sqrt(var_th_[k])));
    problem->AddResidualBlock(owned->back().get(), nullptr, w.pose(k - 1), w.pose(k));
  }
}

void StandstillWindow::addToMarginalization(MarginalizationInfo* info, SlidingWindow& w) const {
  if (still_[0])
    info->addResidualBlock(ResidualBlockInfo(new ZeroVelocityFactor(sigma_v_[0]), nullptr, {w.speedBias(0)}, {0}));
  if (w.frames() > 1 && still_[1])
    info->addResidualBlock(ResidualBlockInfo(new ZeroMotionFactor(std::sqrt(var_p_[1]), std::sqrt(var_th_[1])), nullptr,
                                             {w.pose(0), w.pose(1)}, {0}));
}

}  // namespace vins_estimator
