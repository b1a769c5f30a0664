// When did the sensor data of a stamp become available? (issue 15: latency from the frame stamp to the odometry
// publish, on any clock.) Camera stamps and the wall clock are different clocks (a bag from 2014, a simulator
// starting at 0, a live driver), but the IMU stream is delivered as it is measured: the arrival of the first IMU
// sample at or past a stamp is when that instant became observable. A frame's capture time is that, or the frame's
// own arrival if earlier; publish minus capture is the frame's whole latency (transport, front end, queue, solve),
// for live sensors, a bag played at any rate, or the offline runner.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>

namespace vins_estimator {

class StreamClock {
 public:
  // A sample with stamp t_ns (increasing) arrived at arrival_ns (steady clock).
  void add(int64_t t_ns, int64_t arrival_ns);
  // Arrival of the first sample at or past t_ns, if it is still held (the newest kMarks samples); else false.
  bool arrivalAt(int64_t t_ns, int64_t* arrival_ns) const;
  void clear() { marks_.clear(); }

  static constexpr size_t kMarks = 4096;  // ~20 s of a 200 Hz IMU: frames reach the back end long before

 private:
  struct Mark {
    int64_t t_ns, arrival_ns;
  };
  std::deque<Mark> marks_;
};

}  // namespace vins_estimator
