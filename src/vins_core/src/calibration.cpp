#include "vins_core/calibration.h"

namespace vins_core {

CameraCalib loadCameraCalib(const YamlConfig& cfg, const std::string& s) {
  cfg.rejectUnknownKeys(s, {"model", "image_width", "image_height", "intrinsics", "distortion", "body_T_cam"});
  CameraCalib c;
  const std::string model = cfg.getString(s + ".model");
  if (model == "pinhole_radtan") {
    c.model = CameraModelType::kPinholeRadtan;
  } else if (model == "equidistant") {
    c.model = CameraModelType::kEquidistant;
  } else {
    cfg.fail(s + ".model", "unknown camera model '" + model + "' (pinhole_radtan | equidistant)");
  }
  c.width = cfg.getPositiveInt(s + ".image_width");
  c.height = cfg.getPositiveInt(s + ".image_height");
  const auto k = cfg.getDoubles(s + ".intrinsics", 4);
  if (k[0] <= 0 || k[1] <= 0) cfg.fail(s + ".intrinsics", "focal lengths fx, fy must be > 0");
  if (k[2] < 0 || k[2] > c.width || k[3] < 0 || k[3] > c.height)
    cfg.fail(s + ".intrinsics", "principal point lies outside the image");
  c.fx = k[0];
  c.fy = k[1];
  c.cx = k[2];
  c.cy = k[3];
  const auto d = cfg.getDoubles(s + ".distortion", 4);
  for (int i = 0; i < 4; ++i) c.dist[i] = d[i];
  c.T_b_c = cfg.getTransform(s + ".body_T_cam");
  return c;
}

StereoCalib loadStereoCalib(const YamlConfig& cfg) {
  StereoCalib sc;
  sc.cam0 = loadCameraCalib(cfg, "cam0");
  sc.cam1 = loadCameraCalib(cfg, "cam1");
  const double baseline = sc.T_c1_c0().topRightCorner<3, 1>().norm();
  if (baseline < 1e-3) cfg.fail("cam1.body_T_cam", "stereo baseline is below 1 mm: cam0 and cam1 coincide");
  return sc;
}

ImuNoise loadImuNoise(const YamlConfig& cfg) {
  cfg.rejectUnknownKeys("imu", {"rate_hz", "acc_n", "gyr_n", "acc_w", "gyr_w", "g_norm"});
  ImuNoise n;
  n.rate_hz = cfg.getPositive("imu.rate_hz");
  n.acc_n = cfg.getPositive("imu.acc_n");
  n.gyr_n = cfg.getPositive("imu.gyr_n");
  n.acc_w = cfg.getPositive("imu.acc_w");
  n.gyr_w = cfg.getPositive("imu.gyr_w");
  n.g_norm = cfg.getPositive("imu.g_norm");
  if (n.g_norm < 9.0 || n.g_norm > 10.5) cfg.fail("imu.g_norm", "gravity must be between 9.0 and 10.5 m/s^2");
  return n;
}

double loadMaxStampJump(const YamlConfig& cfg) {
  const double v = cfg.getPositive("max_stamp_jump");
  if (v < 1.0 || v > 3600.0) cfg.fail("max_stamp_jump", "must be 1..3600 s (a frame gap longer than this resets)");
  return v;
}

const std::set<std::string>& knownTopLevelKeys() {
  static const std::set<std::string> keys{"imu_topic",      "image0_topic", "image1_topic", "output_path",
                                          "max_stamp_jump", "cam0",         "cam1",         "imu",
                                          "feature_tracker", "estimator"};
  return keys;
}

}  // namespace vins_core
