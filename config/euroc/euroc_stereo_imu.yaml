# VINS-Stereo configuration for the EuRoC MAV dataset (VI-Sensor, ADIS16448 IMU).
# Calibration copied from the EuRoC sensor.yaml files (mav0/cam0, cam1, imu0): body = IMU frame.
# Key names follow VINS-Fusion where one exists. Every key is required; unknown keys are refused.

imu_topic: "/imu0"
image0_topic: "/cam0/image_raw"
image1_topic: "/cam1/image_raw"
output_path: "/tmp/vins_stereo_output"   # TUM trajectory, timing CSVs and init log are written here
max_stamp_jump: 5.0   # [s] a camera stamp this far after the previous frame, or > 0.5 s before it (bag restarted),
                      # resets tracker and estimator (1..3600; keep it above estimator.max_feature_gap)

cam0:
  model: pinhole_radtan                   # pinhole_radtan | equidistant
  image_width: 752
  image_height: 480
  intrinsics: [458.654, 457.296, 367.215, 248.375]           # fx fy cx cy
  distortion: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]  # k1 k2 p1 p2
  body_T_cam: [0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,
               0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768,
               -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949,
               0.0, 0.0, 0.0, 1.0]
cam1:
  model: pinhole_radtan
  image_width: 752
  image_height: 480
  intrinsics: [457.587, 456.134, 379.999, 255.238]
  distortion: [-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05]
  body_T_cam: [0.0125552670891, -0.999755099723, 0.0182237714554, -0.0198435579556,
               0.999598781151, 0.0130119051815, 0.0251588363115, 0.0453689425024,
               -0.0253898008918, 0.0179005838253, 0.999517347078, 0.00786212447038,
               0.0, 0.0, 0.0, 1.0]

# IMU noise: continuous-time densities and random walks (Kalibr's convention, the EuRoC sensor.yaml values), not
# VINS-Fusion's per-sample values: from a VINS-Fusion config divide acc_n, gyr_n by sqrt(2 rate_hz) (20 at 200 Hz)
# and acc_w, gyr_w by sqrt(rate_hz) (14.1 at 200 Hz); README "Configuration" says why.
imu:
  rate_hz: 200
  acc_n: 2.0e-3        # accelerometer noise density [m/s^2/sqrt(Hz)]
  gyr_n: 1.6968e-4     # gyroscope noise density [rad/s/sqrt(Hz)]
  acc_w: 3.0e-3        # accelerometer random walk [m/s^3/sqrt(Hz)]
  gyr_w: 1.9393e-5     # gyroscope random walk [rad/s^2/sqrt(Hz)]
  g_norm: 9.81         # gravity magnitude [m/s^2]

feature_tracker:
  max_cnt: 200                 # maximum features per frame (paper 2.1, typ. 100-200)
  min_dist: 25                 # circular mask radius around existing features [px]
  detection_rate: 10.0         # Shi-Tomasi detection rate [Hz]; tracking runs every frame (paper 3.1)
  quality_level: 0.003         # Shi-Tomasi quality level (relative to the strongest corner in the mask)
  detection_level: 1           # Shi-Tomasi on this pyramid level (1 = half resolution, 1/4 of the cost)
  F_threshold: 1.0             # fundamental-matrix RANSAC threshold [px]
  epipolar_max_px: 1.5         # d_max,pixel of eq. 14
  stereo_offset_gain: 0.9      # K_s of eq. 7
  use_imu_prediction: true     # eqs. 1-5 initial guess for KLT
  flow_back: true              # reverse KLT check of the temporal tracks
  stereo_flow_back: false      # reverse KLT check of the stereo matches (eq. 14 + F-RANSAC filter them; ~1 ms)
  klt_window: 11               # KLT window size [px] (cost ~ window^2)
  klt_pyramid_levels: 3        # top pyramid level of the temporal KLT without prediction
  klt_pyramid_levels_predicted: 2  # the same when eqs. 1-5 gave the guess (only translation is left to find)
  stereo_pyramid_levels: 3     # stereo KLT top level (3 reaches ~40 px off the eq. 6-7 guess: near objects)
  stereo_sync_tolerance_ms: 3.0
  equalize: false              # CLAHE before tracking
  stereo_gain_compensation: true  # scale the right image to the left's median intensity before stereo KLT
  max_mono_frames: 3           # drop a track after this many frames without a right match (0 = keep)
  stereo_aware_detection: true # skip detection in cells where stereo matching keeps failing
  publish_debug_image: true    # drawn only when /feature_tracker/feature_img has subscribers
  opencv_threads: 1            # OpenCV's worker threads for the image operations (process-wide; 1..16); 1 = on the tracker's thread: the default pool's idle spinning cost 17 % more CPU on 2 cores for no shorter run
  max_queued_pairs: 10         # [pairs] held by the tracker node for IMU/bias; one more drops the OLDEST (counted, logged); 2..1000
  image_bit_depth: 16          # [bits] significant bits of mono16 images: 12 for a 12-bit camera scales 0..4095 to
                               # 0..255 (16 = value / 256); mono8/colour images ignore it (8..16)

estimator:
  window_size: 10              # N of eq. 16
  estimate_extrinsic: false
  extrinsic_prior_trans_m: 0.02  # [m] with estimate_extrinsic: sigma of body_T_cam's translation, a prior in the first marginalization
  extrinsic_prior_rot_deg: 1.0   # [deg] the same for its rotation (README "Online extrinsics")
  estimate_td: true            # estimate td online as a window state (VINS-Fusion's key; README "Time offset")
  td: 0.0                      # [s] initial (or, estimate_td false, fixed) td; camera stamp + td = IMU time, |td| <= 0.1
  keyframe_parallax: 20.0      # [px] mean parallax that makes a keyframe (20: real imu_april and rendered tests, docs/benchmarks.md)
  min_tracked_for_keyframe: 20
  max_num_iterations: 5        # Ceres Dogleg iterations (paper 3.1)
  max_solver_time: 0.04        # [s]
  trust_region: dogleg         # dogleg | levenberg_marquardt
  ba_solver: schur             # schur | ceres: local BA solver; schur = Ceres' steps on the depth-eliminated system, 0.34x the back end's CPU, accuracy suite 0.86x the ceres ATE over 3 seeds (ea6d6b7, docs/benchmarks.md "Back end")
  cauchy_scale: 1.0            # eq. 19, in pixel-normalized units (sqrt_info scaled)
  reprojection_sigma_px: 1.5   # visual measurement standard deviation [px]
  min_depth: 0.1               # [m]
  max_depth: 40.0              # [m]
  init_min_features: 30
  init_max_gravity_error: 0.5  # [m/s^2]
  init_bias_acc_sigma: 0.1     # [m/s^2] prior sigma of the initializer's accelerometer bias until the first marginalization (a still start cannot tell tilt from bias)
  init_bias_gyr_sigma: 0.01    # [rad/s] the same for the gyroscope bias
  max_bias_acc: 2.0            # failure detection bounds
  max_bias_gyr: 0.5
  max_position_jump: 5.0       # [m] between updates
  max_rotation_jump_deg: 50.0
  min_tracked_features: 10
  max_feature_gap: 2.0         # [s] bridged by IMU propagation while tracking (no features / no frames); longer: reset
  gauge_anchor: yaw_position   # yaw_position | full_pose | none: window moved back onto the oldest frame after a solve
  pose_covariance: false       # marginal covariance of the newest pose/velocity (odometry, imu_propagate, covariance.csv); ~6 ms CPU per update (bench backend), so off
  keyframe_max_interval: 2.0   # [s] low parallax (hover): a keyframe at least this often, so no IMU interval grows longer (0.5 costs real imu_april 0.60 -> 0.68 deg, docs/benchmarks.md)
  # Standstill (zero-velocity update, OpenVINS' keys): IMU quiet + features still + slow -> zero speed and zero motion
  try_zupt: false              # off: measured not to help (never fires on real data; docs/benchmarks.md)
  zupt_max_velocity: 0.1       # [m/s] no standstill above this estimated speed
  zupt_noise_multiplier: 3.0   # x the IMU noise sigma (from the densities): quiet test bound and constraint sigmas
  zupt_max_disparity: 0.5      # [px] mean feature motion between consecutive frames (at least 20 common tracks)
  zupt_only_at_beginning: false  # true: only until the first motion after initialization
  # Faults in flight (issue 15; README "Faults"): bounded queues and sensor outages
  max_queued_frames: 10        # [frames] waiting for the back end; one more drops the OLDEST (event queue_overflow); 2..1000
  max_queued_imu: 4000         # [samples] IMU buffer memory limit (never reached in normal use; >= (max_feature_gap + 1 s) x rate_hz)
  imu_timeout: 0.2             # [s] a frame this far past the last IMU sample is dropped (event imu_outage); reset when the IMU is back
  camera_timeout: 0.2          # [s] no window update this long: imu_propagate marked stale (event stale_output, covariance grows); <= 10
