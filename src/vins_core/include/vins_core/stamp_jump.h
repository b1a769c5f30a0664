// Camera clock jumps (issue 15): a bag restarted without restarting the nodes sends stamps from the past, a paused
// or re-synced clock can leap ahead. Like VINS-Fusion's "image discontinue" rule (reset when a frame is older than
// the last one or far after it), but a frame only slightly older (network reordering, a repeated message) is still
// dropped as out of order, not treated as a new recording. Shared by the tracker and the estimator so both nodes
// reset on the same frames.
#pragma once

#include <cstdint>
#include <sstream>
#include <string>

namespace vins_core {

// A stamp going back by no more than this is a late or repeated frame (dropped), not a restart.
constexpr double kStampBackToleranceS = 0.5;

enum class StampJump { kNone, kBack, kForward };

// prev_ns < 0 or INT64_MIN: no previous frame. max_jump_s: config max_stamp_jump [s].
inline StampJump classifyStampJump(int64_t prev_ns, int64_t stamp_ns, double max_jump_s) {
  if (prev_ns < 0) return StampJump::kNone;
  const double dt = static_cast<double>(stamp_ns - prev_ns) * 1e-9;
  if (dt < -kStampBackToleranceS) return StampJump::kBack;
  if (dt > max_jump_s) return StampJump::kForward;
  return StampJump::kNone;
}

// "stamp jumped back by 10 s (from ... ns to ... ns)" / "stamp jumped forward by 30 s (> max_stamp_jump 5 s) ...".
inline std::string describeStampJump(int64_t prev_ns, int64_t stamp_ns, double max_jump_s) {
  const double dt = static_cast<double>(stamp_ns - prev_ns) * 1e-9;
  std::ostringstream s;
  if (dt < 0)
    s << "stamp jumped back by " << -dt << " s";
  else
    s << "stamp jumped forward by " << dt << " s (> max_stamp_jump " << max_jump_s << " s)";
  s << " (from " << prev_ns << " ns to " << stamp_ns << " ns); reset";
  return s.str();
}

}  // namespace vins_core
