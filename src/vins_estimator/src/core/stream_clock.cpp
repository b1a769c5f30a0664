#include "vins_estimator/stream_clock.h"

#include <algorithm>

namespace vins_estimator {

void StreamClock::add(int64_t t_ns, int64_t arrival_ns) {
  if (!marks_.empty() && t_ns <= marks_.back().t_ns) return;  // the buffer drops those samples too
  if (marks_.size() >= kMarks) marks_.pop_front();
  marks_.push_back({t_ns, arrival_ns});
}

bool StreamClock::arrivalAt(int64_t t_ns, int64_t* arrival_ns) const {
  const auto it = std::lower_bound(marks_.begin(), marks_.end(), t_ns,
                                   [](const Mark& m, int64_t t) { return m.t_ns < t; });
  if (it == marks_.end() || (it == marks_.begin() && it->t_ns > t_ns)) return false;  // not yet, or too old
  *arrival_ns = it->arrival_ns;
  return true;
}

}  // namespace vins_estimator
