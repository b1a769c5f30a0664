// Synthetic feature-level data for the back-end tests and benchmark: a smooth analytic trajectory with exact
// derivatives (so the IMU is exact before noise), landmarks on the walls of a room, stereo projections with pixel
// noise, and an emulated tracker (stable ids, at most max_features, track counts). No images.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "vins_core/calibration.h"
#include "vins_core/feature_frame.h"
#include "vins_estimator/estimator.h"

namespace vins_sim {

struct TruthState {
  Eigen::Vector3d p, v, a;   // world, z up
  Eigen::Matrix3d R;         // R_w_b
  Eigen::Vector3d omega_b;   // body angular velocity
};

// ZYX Euler angles with analytic first derivatives; body rates from the standard ZYX kinematics.
struct Trajectory {
  bool moving = true;
  double yaw0 = 0.5, roll0 = 0.06, pitch0 = -0.04;  // static attitude (non-zero tilt so gravity direction matters)
  Eigen::Vector3d p0{0.3, -0.2, 1.5};

  TruthState at(double t) const {
    TruthState s;
    double yaw = yaw0, roll = roll0, pitch = pitch0, dyaw = 0, droll = 0, dpitch = 0;
    s.p = p0;
    s.v.setZero();
    s.a.setZero();
    if (moving) {
      // Lissajous flight in a 4 x 3 x 0.6 m box; periods of 16 s, 21 s, 9 s.
      const double w1 = 2 * M_PI / 16, w2 = 2 * M_PI / 21, w3 = 2 * M_PI / 9;
      const double A = 1.8, B = 1.4, C = 0.3;
      s.p = p0 + Eigen::Vector3d(A * std::sin(w1 * t), B * std::sin(w2 * t), C * std::sin(w3 * t));
      s.v = Eigen::Vector3d(A * w1 * std::cos(w1 * t), B * w2 * std::cos(w2 * t), C * w3 * std::cos(w3 * t));
      s.a = Eigen::Vector3d(-A * w1 * w1 * std::sin(w1 * t), -B * w2 * w2 * std::sin(w2 * t),
                            -C * w3 * w3 * std::sin(w3 * t));
      const double wy = 2 * M_PI / 14, wr = 2 * M_PI / 5, wp = 2 * M_PI / 7;
      yaw = yaw0 + 0.6 * std::sin(wy * t);
      dyaw = 0.6 * wy * std::cos(wy * t);
      roll = roll0 + 0.12 * std::sin(wr * t);
      droll = 0.12 * wr * std::cos(wr * t);
      pitch = pitch0 + 0.1 * std::sin(wp * t);
      dpitch = 0.1 * wp * std::cos(wp * t);
    }
    s.R = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
           Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
              .toRotationMatrix();
    s.omega_b = Eigen::Vector3d(droll - std::sin(pitch) * dyaw,
                                std::cos(roll) * dpitch + std::sin(roll) * std::cos(pitch) * dyaw,
                                -std::sin(roll) * dpitch + std::cos(roll) * std::cos(pitch) * dyaw);
    return s;
  }
};

// Cameras look along body x (cam z -> body x, cam x -> -body y, cam y -> -body z); 11 cm baseline.
inline vins_core::StereoCalib simCalib() {
  vins_core::StereoCalib c;
  for (auto* cam : {&c.cam0, &c.cam1}) {
    cam->width = 752;
    cam->height = 480;
    cam->fx = cam->fy = 460.0;
    cam->cx = 376.0;
    cam->cy = 240.0;
  }
  Eigen::Matrix3d R_b_c;
  R_b_c << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  c.cam0.T_b_c.setIdentity();
  c.cam0.T_b_c.topLeftCorner<3, 3>() = R_b_c;
  c.cam0.T_b_c.topRightCorner<3, 1>() = Eigen::Vector3d(0.05, 0.04, -0.02);
  Eigen::Matrix4d T_c0_c1 = Eigen::Matrix4d::Identity();
  T_c0_c1(0, 3) = 0.11;
  c.cam1.T_b_c = c.cam0.T_b_c * T_c0_c1;
  return c;
}

struct SimOptions {
  double duration_s = 60.0;
  double cam_rate_hz = 20.0;
  double imu_rate_hz = 200.0;
  double pixel_noise = 0.5;
  bool imu_noise = true;
  double acc_n = 2.0e-3, gyr_n = 1.7e-4, acc_w = 3.0e-4, gyr_w = 2.0e-5;  // densities
  Eigen::Vector3d b_a{0.04, -0.03, 0.06}, b_g{0.004, -0.003, 0.005};
  int max_features = 200;
  int num_landmarks = 4000;
  double g = 9.81;
  unsigned seed = 7;
  // Camera-IMU time offset td [s]: the frame stamped t shows the scene at IMU time t + td (camera stamp + td = IMU
  // time); the truth and the IMU stay on the IMU clock.
  double time_offset_s = 0.0;
  bool feature_velocity = false;  // fill FeaturePoint::left_velocity as the tracker does (consecutive frames)
};

// The noise the simulator draws with, as the estimator's configuration takes it.
inline vins_core::ImuNoise imuNoise(const SimOptions& so) {
  vins_core::ImuNoise n;
  n.rate_hz = so.imu_rate_hz;
  n.acc_n = so.acc_n;
  n.gyr_n = so.gyr_n;
  n.acc_w = so.acc_w;
  n.gyr_w = so.gyr_w;
  n.g_norm = so.g;
  return n;
}

struct SimData {
  std::vector<vins_core::ImuSample> imu;
  std::vector<vins_core::FeatureFrame> frames;
  std::vector<TruthState> truth;          // per frame
  std::vector<Eigen::Vector3d> bias_a, bias_g;  // per frame (true biases)
  std::vector<Eigen::Vector3d> landmarks;
};

// Points on the floor, ceiling and walls of a 12 x 12 x 4 m room centred on the flight volume.
// The estimator config of `yaml` with the simulator's calibration and noise: the pixel sigma is the simulated one
// and the solver time cap is lifted, so that results depend on the iteration limit only, not on the machine's load.
inline vins_estimator::EstimatorConfig estimatorConfig(const std::string& yaml, const SimOptions& so) {
  vins_estimator::EstimatorConfig c = vins_estimator::EstimatorConfig::load(yaml);
  c.reprojection_sigma_px = so.pixel_noise;
  c.max_solver_time = 2.0;
  c.calib = simCalib();
  c.imu = imuNoise(so);
  return c;
}

inline std::vector<Eigen::Vector3d> roomLandmarks(int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> ux(-6, 6), uz(0, 4), uf(0, 1);
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(n);
  for (int i = 0; i < n; ++i) {
    const double f = uf(rng);
    if (f < 0.7) {  // walls
      const int w = static_cast<int>(uf(rng) * 4) % 4;
      const double s = ux(rng), z = uz(rng);
      if (w == 0) pts.emplace_back(6, s, z);
      if (w == 1) pts.emplace_back(-6, s, z);
      if (w == 2) pts.emplace_back(s, 6, z);
      if (w == 3) pts.emplace_back(s, -6, z);
    } else {
      pts.emplace_back(ux(rng), ux(rng), f < 0.85 ? 0.0 : 4.0);
    }
  }
  return pts;
}

constexpr int kIdStride = 100000;  // track id = landmark index + kIdStride * epoch

inline int64_t secToNs(double t) { return static_cast<int64_t>(std::llround(t * 1e9)); }

inline SimData simulate(const Trajectory& traj, const SimOptions& o) {
  SimData d;
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  d.landmarks = roomLandmarks(o.num_landmarks, rng);
  const vins_core::StereoCalib calib = simCalib();
  const Eigen::Vector3d g_up(0, 0, o.g);

  // IMU: exact specific force and rate plus white noise and bias random walk (discrete sigmas).
  const double dt = 1.0 / o.imu_rate_hz;
  const int n_imu = static_cast<int>(std::floor(o.duration_s * o.imu_rate_hz + 1e-9)) + 1;
  Eigen::Vector3d ba = o.b_a, bg = o.b_g;
  std::vector<Eigen::Vector3d> ba_at, bg_at;
  for (int k = 0; k < n_imu; ++k) {
    const double t = k * dt;
    const TruthState s = traj.at(t);
    vins_core::ImuSample m;
    m.t_ns = secToNs(t);
    m.acc = s.R.transpose() * (s.a + g_up) + ba;
    m.gyr = s.omega_b + bg;
    if (o.imu_noise) {
      const double sa = o.acc_n / std::sqrt(dt), sg = o.gyr_n / std::sqrt(dt);
      m.acc += sa * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
      m.gyr += sg * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    }
    d.imu.push_back(m);
    ba_at.push_back(ba);
    bg_at.push_back(bg);
    if (o.imu_noise) {
      ba += o.acc_w * std::sqrt(dt) * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
      bg += o.gyr_w * std::sqrt(dt) * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    }
  }

  // Frames: an emulated tracker keeps visible tracks and tops up with new visible landmarks.
  const int n_frames = static_cast<int>(std::floor(o.duration_s * o.cam_rate_hz + 1e-9)) + 1;
  std::vector<int> track_count(d.landmarks.size(), 0);
  std::vector<int> epoch(d.landmarks.size(), 0);  // a lost track that reappears gets a new id, like a tracker
  std::vector<Eigen::Vector3d> prev_norm(d.landmarks.size(), Eigen::Vector3d::UnitZ());  // feature_velocity
  std::vector<int> order(d.landmarks.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::shuffle(order.begin(), order.end(), rng);
  std::set<int> tracked;
  const Eigen::Matrix3d R_b_c0 = calib.cam0.R_b_c(), R_b_c1 = calib.cam1.R_b_c();
  const Eigen::Vector3d p_b_c0 = calib.cam0.p_b_c(), p_b_c1 = calib.cam1.p_b_c();
  for (int f = 0; f < n_frames; ++f) {
    const double t = f / o.cam_rate_hz;
    const TruthState s = traj.at(t + o.time_offset_s);  // what the camera sees
    const int imu_idx = std::min(n_imu - 1, static_cast<int>(std::llround(t * o.imu_rate_hz)));
    d.truth.push_back(o.time_offset_s == 0.0 ? s : traj.at(t));  // the state at the stamp, on the IMU clock
    d.bias_a.push_back(ba_at[imu_idx]);
    d.bias_g.push_back(bg_at[imu_idx]);
    auto project = [&](int id, const Eigen::Matrix3d& R_b_c, const Eigen::Vector3d& p_b_c,
                       const vins_core::CameraCalib& cam, Eigen::Vector2d* uv) {
      const Eigen::Vector3d p_b = s.R.transpose() * (d.landmarks[id] - s.p);
      const Eigen::Vector3d p_c = R_b_c.transpose() * (p_b - p_b_c);
      if (p_c.z() < 0.3) return false;
      *uv = Eigen::Vector2d(cam.fx * p_c.x() / p_c.z() + cam.cx, cam.fy * p_c.y() / p_c.z() + cam.cy);
      return uv->x() >= 2 && uv->y() >= 2 && uv->x() < cam.width - 2 && uv->y() < cam.height - 2;
    };
    vins_core::FeatureFrame frame;
    frame.stamp_ns = secToNs(t);
    std::set<int> next;
    auto emit = [&](int id) {
      Eigen::Vector2d uv, uv_r;
      if (!project(id, R_b_c0, p_b_c0, calib.cam0, &uv)) return false;
      vins_core::FeaturePoint fp;
      fp.id = id + kIdStride * epoch[id];
      fp.left_uv = uv + o.pixel_noise * Eigen::Vector2d(n01(rng), n01(rng));
      fp.left_norm = Eigen::Vector3d((fp.left_uv.x() - calib.cam0.cx) / calib.cam0.fx,
                                     (fp.left_uv.y() - calib.cam0.cy) / calib.cam0.fy, 1.0);
      if (project(id, R_b_c1, p_b_c1, calib.cam1, &uv_r)) {
        fp.has_right = true;
        fp.right_uv = uv_r + o.pixel_noise * Eigen::Vector2d(n01(rng), n01(rng));
        fp.right_norm = Eigen::Vector3d((fp.right_uv.x() - calib.cam1.cx) / calib.cam1.fx,
                                        (fp.right_uv.y() - calib.cam1.cy) / calib.cam1.fy, 1.0);
      }
      fp.track_count = ++track_count[id];
      if (o.feature_velocity && fp.track_count > 1)
        fp.left_velocity = (fp.left_norm - prev_norm[id]).head<2>() * o.cam_rate_hz;
      prev_norm[id] = fp.left_norm;
      frame.features.push_back(fp);
      next.insert(id);
      return true;
    };
    for (int id : tracked) {
      if (!emit(id)) {
        track_count[id] = 0;
        ++epoch[id];
      }
    }
    for (int id : order) {
      if (static_cast<int>(next.size()) >= o.max_features) break;
      if (next.count(id) || tracked.count(id)) continue;
      if (track_count[id] != 0) continue;
      emit(id);
    }
    tracked = next;
    d.frames.push_back(frame);
  }
  return d;
}

// IMU samples in (t0, t1] plus the first one after t1 (the MeasurementBuffer contract).
inline std::vector<vins_core::ImuSample> imuBetween(const std::vector<vins_core::ImuSample>& imu,
                                                         int64_t t0, int64_t t1) {
  std::vector<vins_core::ImuSample> out;
  for (const auto& m : imu) {
    if (m.t_ns <= t0) continue;
    out.push_back(m);
    if (m.t_ns >= t1) break;
  }
  return out;
}

// Posyaw alignment (Zhang & Scaramuzza 2018): yaw + translation least squares mapping est onto gt. The same closed
// form as vins_py_tools/eval/align.py (the repository's one alignment for evaluation), kept here because the gtests
// and vins_backend_bench run in C++ without Python and align inside the process, after each simulated flight.
struct PosYaw {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double rmse = 0.0;  // ATE [m] after alignment
};

inline PosYaw alignPosYaw(const std::vector<Eigen::Vector3d>& est, const std::vector<Eigen::Vector3d>& gt) {
  PosYaw a;
  const size_t n = est.size();
  if (n == 0) return a;
  Eigen::Vector3d me = Eigen::Vector3d::Zero(), mg = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    me += est[i];
    mg += gt[i];
  }
  me /= n;
  mg /= n;
  // Yaw maximizing sum of gt_c . Rz(yaw) est_c over the horizontal components (closed form).
  double s = 0, c = 0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d e = est[i] - me, g = gt[i] - mg;
    c += e.x() * g.x() + e.y() * g.y();
    s += e.x() * g.y() - e.y() * g.x();
  }
  a.R = Eigen::AngleAxisd(std::atan2(s, c), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  a.t = mg - a.R * me;
  double se = 0;
  for (size_t i = 0; i < n; ++i) se += (a.R * est[i] + a.t - gt[i]).squaredNorm();
  a.rmse = std::sqrt(se / n);
  return a;
}

inline double atePosYaw(const std::vector<Eigen::Vector3d>& est, const std::vector<Eigen::Vector3d>& gt) {
  return alignPosYaw(est, gt).rmse;
}

}  // namespace vins_sim
