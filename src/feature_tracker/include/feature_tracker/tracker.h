// The stereo front end of paper 2.1: one stereo pair in, one FeatureFrame out. Owns track ids and counts, the gyro
// buffer for the eq. 1-5 prediction and the per-module timing. No ROS.
#pragma once

#include <cmath>

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "vins_core/camera_model.h"
#include "feature_tracker/detector.h"
#include "vins_core/feature_frame.h"
#include "vins_core/timing.h"
#include "feature_tracker/klt_tracker.h"
#include "feature_tracker/rotation_predictor.h"
#include "feature_tracker/stereo_matcher.h"
#include "feature_tracker/tracker_config.h"

namespace feature_tracker {

// Thrown by StereoTracker::track for an image it cannot use; what() gives the stream and the reason. The tracker's
// state is unchanged, so the caller can count the frame and go on.
class ImageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// What happened to the features of one frame (for tests, ft_bench and the debug image).
struct TrackingStats {
  int prev_features = 0;       // left features of the previous frame
  int klt_attempted = 0;       // temporal KLT inputs
  int klt_lost = 0;            // KLT status 0 or left the image
  int flow_back_rejected = 0;  // reverse check failed
  int ransac_left_rejected = 0, ransac_right_rejected = 0, ransac_stereo_rejected = 0;
  int tracked = 0;             // surviving temporal tracks
  int detected = 0;            // new corners this frame
  int dropped_mono = 0;        // tracks dropped after max_mono_frames without a right match
  int stereo_attempted = 0, stereo_klt_failed = 0, stereo_epipolar_rejected = 0, stereo_matched = 0;
  bool prediction_used = false;       // eqs. 1-5 were applied (IMU covered the interval)
  double mean_guess_error_px = 0;     // |initial guess - KLT result| over successful tracks
  double median_guess_error_px = 0;
  std::vector<double> epipolar_px;    // eq. 13 residuals of the accepted stereo matches
  double stereo_gain = 1.0;           // brightness factor applied to the right image
  double mean_disparity_px = 0;       // d_bar of eq. 7 after this frame
  Eigen::Matrix3d R_ck1_ck = Eigen::Matrix3d::Identity();  // eq. 4 rotation used
};

class StereoTracker {
 public:
  explicit StereoTracker(const TrackerConfig& cfg);

  void addImu(int64_t t_ns, const Eigen::Vector3d& gyro);  // raw gyro [rad/s], for eqs. 1-3
  void setGyroBias(const Eigen::Vector3d& b_g);             // from the estimator's bias output
  // Camera-IMU time offset td [s] (camera stamp + td = IMU time), from the estimator's estimate: the eq. 1-3
  // gyro interval of a pair is (previous stamp + td, stamp + td] on the IMU clock.
  void setTimeOffset(double td_s) { td_ns_ = static_cast<int64_t>(std::llround(td_s * 1e9)); }
  int64_t timeOffsetNs() const { return td_ns_; }
  // mono8 images of the configured size; throws ImageError otherwise (state untouched). A stamp jumping back by more
  // than kStampBackToleranceS or forward by more than max_stamp_jump (vins_core/stamp_jump.h) first resets the
  // tracks (clockJumps(), lastClockJump()); a smaller step back throws as out of order.
  vins_core::FeatureFrame track(int64_t stamp_ns, const cv::Mat& left, const cv::Mat& right);
  const vins_core::FrontendTiming& lastTiming() const { return timing_; }
  const TrackingStats& lastStats() const { return stats_; }
  cv::Mat drawDebug() const;  // only called when someone looks

  const TrackerConfig& config() const { return cfg_; }
  const vins_core::CameraModel& leftCamera() const { return *cam_l_; }
  const vins_core::CameraModel& rightCamera() const { return *cam_r_; }
  int clockJumps() const { return clock_jumps_; }
  const std::string& lastClockJump() const { return last_clock_jump_; }  // "stamp jumped back by 10 s ..."
  size_t numTracks() const { return tracks_.size(); }
  int droppedImuSamples() const { return predictor_.droppedSamples(); }
  int64_t imuMaxGapNs() const { return predictor_.max_gap_ns; }  // a longer IMU hole voids the prediction

  // Checks one image against the configuration; throws ImageError naming `stream` and the reason.
  void checkImage(const cv::Mat& img, const std::string& stream, const vins_core::CameraCalib& calib) const;

 private:
  struct Track {
    int id;
    int count;
    cv::Point2f uv;
    Eigen::Vector3d norm;
    bool has_right = false;
    int mono_frames = 0;  // consecutive frames without a right match
    cv::Point2f right_uv;
    Eigen::Vector3d right_norm;
  };
  // This frame's tracks and, for each of the first num_tracked (the temporal ones), its state in the previous frame.
  struct FrameTracks {
    std::vector<Track> next, prev_of;
    size_t num_tracked = 0;
  };

  // The steps of track(), in order; each adds its time to its module of timing_ and its counts to stats_.
  void resetOnClockJump(int64_t stamp_ns);
  void prepareImages(const cv::Mat& left_in, const cv::Mat& right_in, cv::Mat* left, cv::Mat* right);  // CLAHE
  // tracker_temporal.cpp: eqs. 1-5 guess, KLT with the reverse check, F-RANSAC between the last two left frames.
  std::vector<cv::Point2f> predict(int64_t stamp_ns, const std::vector<cv::Point2f>& prev_uv);
  FrameTracks trackTemporal(const std::vector<cv::Point2f>& prev_uv, const std::vector<cv::Point2f>& guess);
  void rejectTemporalOutliers(FrameTracks* f);
  void recordPredictions(const std::vector<cv::Point2f>& prev_uv, const std::vector<cv::Point2f>& guess,
                         const std::vector<Track>& next);
  // tracker_detection.cpp: Shi-Tomasi corners at detection_rate, away from the tracked ones.
  bool detectionDue(int64_t stamp_ns) const;
  void detect(int64_t stamp_ns, const cv::Mat& left, std::vector<Track>* next);
  // tracker_stereo.cpp: right-image gain, stereo KLT with eqs. 6-14, F-RANSAC of the pair and of the right frames.
  cv::Mat gainCompensated(const cv::Mat& left, const cv::Mat& right);
  void matchStereo(const cv::Mat& left, const cv::Mat& right, std::vector<Track>* next);
  void rejectStereoOutliers(FrameTracks* f);
  // tracker_output.cpp: stereo bookkeeping, the FeatureFrame, and what the next frame and drawDebug() keep.
  void updateStereoBookkeeping(std::vector<Track>* next);
  vins_core::FeatureFrame output(int64_t stamp_ns, const FrameTracks& f);
  void finishFrame(int64_t stamp_ns, const cv::Mat& left_in, const cv::Mat& right_in);

  TrackerConfig cfg_;
  std::shared_ptr<const vins_core::CameraModel> cam_l_, cam_r_;
  KltOptions klt_;            // temporal tracking; its levels are those of the left pyramid
  KltOptions klt_predicted_;  // temporal tracking from an eq. 5 guess
  KltOptions stereo_klt_;  // left -> right matching
  RotationPredictor predictor_;
  StereoMatcher stereo_;
  StereoCoverage coverage_;

  std::vector<Track> tracks_;  // current frame
  // Pyramids kept between frames so that their buffers are reused (buildPyramid into): this frame's left one, the
  // previous left one (swapped at the end of track()), the right one, and the gain-compensated right image.
  Pyramid left_pyr_, prev_left_pyr_, right_pyr_;
  cv::Mat right_gain_;
  int64_t prev_stamp_ = -1, last_detection_ns_ = -1;
  int64_t td_ns_ = 0;  // setTimeOffset
  int next_id_ = 0;
  int clock_jumps_ = 0;
  std::string last_clock_jump_;

  vins_core::FrontendTiming timing_;
  TrackingStats stats_;
  // For drawDebug(): this frame's images and the predictions of the tracked points.
  cv::Mat left_img_, right_img_;
  std::vector<cv::Point2f> debug_prev_, debug_pred_;
  std::vector<int> debug_pred_ids_;
};

}  // namespace feature_tracker
