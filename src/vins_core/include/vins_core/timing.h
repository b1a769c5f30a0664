// Per-module timing of one frame in each end (the layout of the paper's Table 2), written by the run outputs
// (timing_frontend.csv, timing_backend.csv) and the benchmarks.
#pragma once

namespace vins_core {

// Wall time of each module; the *_cpu_ms twins are this thread's CPU time (what the frame costs on a shared machine).
struct FrontendTiming {
  double prediction_ms = 0, tracking_ms = 0, stereo_ms = 0, detection_ms = 0, ransac_ms = 0, total_ms = 0;
  double prediction_cpu_ms = 0, tracking_cpu_ms = 0, stereo_cpu_ms = 0, detection_cpu_ms = 0, ransac_cpu_ms = 0,
         total_cpu_ms = 0;
  bool detected = false;
  int num_features = 0, num_stereo = 0;
};

// Back end: wall time of each module per update, with thread CPU twins, and the split of the local BA.
struct BackendTiming {
  double triangulation_ms = 0, local_ba_ms = 0, marginalization_ms = 0, total_ms = 0;  // wall time
  double triangulation_cpu_ms = 0, local_ba_cpu_ms = 0, marginalization_cpu_ms = 0, total_cpu_ms = 0;  // thread CPU
  bool keyframe = false;
  int num_landmarks = 0;  // landmarks in the local BA
  int ba_iterations = 0;  // Ceres iterations (steps tried) of the local BA, <= max_num_iterations
  int ba_jacobian_evals = 0;  // Jacobian evaluations of the local BA (the start point and each accepted step)
  bool ba_time_capped = false;  // the solve stopped at max_solver_time
  // Where the local BA's time goes: thread CPU of building the Problem and of ceres::Solve, and Ceres' own
  // Summary (wall) split of the solve.
  double ba_build_cpu_ms = 0, ba_solve_cpu_ms = 0;
  double ceres_preprocessor_ms = 0, ceres_minimizer_ms = 0, ceres_postprocessor_ms = 0;
  double ceres_linear_solver_ms = 0, ceres_residual_ms = 0, ceres_jacobian_ms = 0;
  int num_residual_blocks = 0;  // in the local BA
  double covariance_cpu_ms = 0;  // newest state's marginal covariance after the solve (part of local_ba_ms)
};

}  // namespace vins_core
