// Resets and dropped or suspicious inputs of the estimator, collected for events.jsonl by the runners.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace vins_estimator {

struct EstimatorEvent {
  int64_t stamp_ns = 0;
  // "reset", "dropped_frame", "imu_gap", "imu_invalid", "imu_short", "init", "clock_jump", ...; from the runners'
  // MeasurementBuffer and ImuPropagator: "queue_overflow", "imu_overflow", "imu_outage", "imu_outage_end",
  // "propagation_stopped", "stale_output", "stale_output_end" (issue 15).
  std::string event;
  std::string reason;
};

// Events in the order they happened; the parts of the estimator add, the runner takes them after each frame.
class EventLog {
 public:
  void add(int64_t stamp_ns, const std::string& event, const std::string& reason) {
    events_.push_back({stamp_ns, event, reason});
  }
  std::vector<EstimatorEvent> take() {
    std::vector<EstimatorEvent> out;
    out.swap(events_);
    return out;
  }

 private:
  std::vector<EstimatorEvent> events_;
};

}  // namespace vins_estimator
