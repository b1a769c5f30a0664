// Wall and thread-CPU time of one module. CPU time is what a shared machine does not inflate; both go into the
// per-module timing (timing.h).
#pragma once

#include <time.h>

#include <chrono>

namespace vins_core {

inline double threadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

// Measures from construction or the last restart().
class Stopwatch {
 public:
  Stopwatch() { restart(); }
  void restart() {
    wall0_ = Clock::now();
    cpu0_ = threadCpuMs();
  }
  double wallMs() const { return std::chrono::duration<double, std::milli>(Clock::now() - wall0_).count(); }
  double cpuMs() const { return threadCpuMs() - cpu0_; }
  void addTo(double* wall_ms, double* cpu_ms) const {
    *wall_ms += wallMs();
    *cpu_ms += cpuMs();
  }

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point wall0_;
  double cpu0_ = 0;
};

}  // namespace vins_core
