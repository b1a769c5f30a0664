// The front end's one configuration struct, loaded from config/<setup>/*.yaml and validated (paper 2.1, 3.1).
#pragma once

#include <string>

#include "vins_core/calibration.h"

namespace feature_tracker {

struct TrackerConfig {
  std::string source_file;  // the YAML it was read from
  std::string imu_topic = "/imu0", image0_topic = "/cam0/image_raw", image1_topic = "/cam1/image_raw";
  vins_core::StereoCalib calib;
  vins_core::ImuNoise imu;

  int max_cnt = 200;               // maximum features per frame
  int min_dist = 25;               // circular mask radius [px]
  double detection_rate = 10.0;    // Shi-Tomasi detection rate [Hz] (paper 3.1)
  double quality_level = 0.01;     // Shi-Tomasi quality
  int detection_level = 0;         // pyramid level Shi-Tomasi runs on (1: half resolution, a quarter of the cost)
  double F_threshold = 1.0;        // fundamental-matrix RANSAC threshold [px]
  double epipolar_max_px = 1.5;    // d_max,pixel of eq. 14
  double stereo_offset_gain = 0.9; // K_s of eq. 7
  bool use_imu_prediction = true;  // eqs. 1-5
  bool flow_back = true;           // reverse KLT check of the temporal tracks
  bool stereo_flow_back = false;   // reverse KLT check of the stereo matches (eq. 14 and F-RANSAC already filter)
  int klt_window = 15;
  int klt_pyramid_levels = 3;            // top pyramid level of the left images and of the temporal KLT
  int klt_pyramid_levels_predicted = 3;  // temporal KLT top level when eqs. 1-5 gave the guess (0..klt_pyramid_levels)
  int stereo_pyramid_levels = 3;         // stereo KLT top level, right pyramid depth (0..klt_pyramid_levels)
  double stereo_sync_tolerance_ms = 3.0;
  bool equalize = false;
  bool stereo_gain_compensation = true;  // scale the right image to the left's median intensity before stereo KLT
  // Paper 2.1 publishes stereo features: a track without a right match for this many consecutive frames is
  // dropped (0 = keep mono tracks), and detection avoids cells where stereo matching keeps failing.
  int max_mono_frames = 3;
  bool stereo_aware_detection = true;  // scale the right image by the median-intensity ratio before stereo KLT
  bool publish_debug_image = true;
  // Stereo pairs the node holds for the IMU or the bias (frame_gate.h); one more drops the oldest (issue 15).
  int max_queued_pairs = 10;
  int opencv_threads = 1;  // OpenCV's worker threads (opencv_threads.h), set by the shells; 1 = none
  int image_bit_depth = 16;  // significant bits of mono16 images (12 for a 12-bit camera); 8-bit images ignore it
  double max_stamp_jump = 5.0;  // [s] (top-level key) a pair this far after the previous one, or a stamp going back, resets

  // Throws ConfigError naming the file and key.
  static TrackerConfig load(const std::string& yaml_path);
};

}  // namespace feature_tracker
