// MeasurementBuffer: pairing frames with IMU samples, dropping out-of-order and duplicate inputs, thread safety.
#include <gtest/gtest.h>

#include <functional>
#include <thread>

#include "vins_estimator/measurement_buffer.h"

using namespace vins_estimator;

namespace {
vins_core::ImuSample imu(int64_t t_ms) {
  vins_core::ImuSample s;
  s.t_ns = t_ms * 1000000;
  s.acc = Eigen::Vector3d(0, 0, 9.81);
  s.gyr = Eigen::Vector3d(0.001 * t_ms, 0, 0);
  return s;
}
vins_core::FeatureFrame frame(int64_t t_ms) {
  vins_core::FeatureFrame f;
  f.stamp_ns = t_ms * 1000000;
  return f;
}
}  // namespace

// With a time offset td (camera stamp + td = IMU time) a frame's interval ends at stamp + td on the IMU clock,
// where the estimator re-stamps it.
TEST(MeasurementBuffer, EndsAFramesIntervalAtItsStampPlusTheTimeOffset) {
  MeasurementBuffer b;
  b.setTimeOffsetNs(12 * 1000000);  // +12 ms
  for (int t = 0; t <= 55; t += 5) b.addImu(imu(t));
  b.addFrame(frame(0));
  b.addFrame(frame(47));  // IMU time 59 ms: not reached yet
  Measurement m;
  ASSERT_TRUE(b.tryPop(&m));
  EXPECT_FALSE(b.tryPop(&m));
  b.addImu(imu(60));
  ASSERT_TRUE(b.tryPop(&m));
  EXPECT_EQ(m.frame.stamp_ns, 47000000);  // the camera stamp is handed over unchanged
  // (12, 59]: 15..55 (9 samples) plus 60 past it for the interpolation.
  ASSERT_EQ(m.imu.size(), 10u);
  EXPECT_EQ(m.imu.front().t_ns, 15000000);
  EXPECT_EQ(m.imu.back().t_ns, 60000000);
  b.setTimeOffsetNs(-8 * 1000000);  // an estimate that moved: the next interval starts where this one ended
  b.addFrame(frame(97));           // IMU time 89 ms
  for (int t = 65; t <= 90; t += 5) b.addImu(imu(t));
  ASSERT_TRUE(b.tryPop(&m));
  ASSERT_EQ(m.imu.size(), 7u);  // 60 (past the last interval's end) .. 85 (6), then 90
  EXPECT_EQ(m.imu.front().t_ns, 60000000);
  EXPECT_EQ(m.imu.back().t_ns, 90000000);
}

TEST(MeasurementBuffer, PairsFramesWithTheirImuInterval) {
  MeasurementBuffer b;
  for (int t = 0; t <= 100; t += 5) b.addImu(imu(t));
  b.addFrame(frame(0));
  b.addFrame(frame(47));
  b.addFrame(frame(95));
  b.addFrame(frame(120));  // no IMU at or past 120 ms yet
  Measurement m;
  ASSERT_TRUE(b.tryPop(&m));
  EXPECT_EQ(m.frame.stamp_ns, 0);
  ASSERT_EQ(m.imu.size(), 1u);  // the sample at the stamp
  ASSERT_TRUE(b.tryPop(&m));
  EXPECT_EQ(m.frame.stamp_ns, 47000000);
  // (0, 47]: 5..45 (9 samples) plus the first one past the stamp (50) for interpolation.
  ASSERT_EQ(m.imu.size(), 10u);
  EXPECT_EQ(m.imu.front().t_ns, 5000000);
  EXPECT_EQ(m.imu.back().t_ns, 50000000);
  ASSERT_TRUE(b.tryPop(&m));
  EXPECT_EQ(m.frame.stamp_ns, 95000000);
  // (47, 95]: 50..95, ends exactly at the stamp: no extra sample.
  ASSERT_EQ(m.imu.size(), 10u);
  EXPECT_EQ(m.imu.front().t_ns, 50000000);
  EXPECT_EQ(m.imu.back().t_ns, 95000000);
  EXPECT_FALSE(b.tryPop(&m));
  EXPECT_EQ(b.pendingFrames(), 1u);
  b.addImu(imu(125));
  ASSERT_TRUE(b.tryPop(&m));
  EXPECT_EQ(m.frame.stamp_ns, 120000000);
  ASSERT_EQ(m.imu.size(), 2u);  // 100, then 125 past the stamp
}

TEST(MeasurementBuffer, DropsAndCountsOutOfOrderAndDuplicates) {
  MeasurementBuffer b;
  for (int t = 0; t <= 200; t += 5) b.addImu(imu(t));
  b.addImu(imu(100));  // out of order
  b.addImu(imu(200));  // duplicate
  b.addFrame(frame(50));
  b.addFrame(frame(50));   // duplicate
  b.addFrame(frame(40));   // out of order
  b.addFrame(frame(100));
  b.addFrame(frame(75));   // out of order
  EXPECT_EQ(b.droppedFrames(), 3);
  EXPECT_EQ(b.droppedImu(), 2);
  std::vector<int64_t> stamps;
  Measurement m;
  while (b.tryPop(&m)) stamps.push_back(m.frame.stamp_ns / 1000000);
  EXPECT_EQ(stamps, (std::vector<int64_t>{50, 100}));
}

TEST(MeasurementBuffer, ProducerAndConsumerThreads) {
  MeasurementBuffer b;
  std::thread producer([&] {
    for (int t = 0; t <= 2000; t += 5) {
      b.addImu(imu(t));
      if (t % 50 == 0) b.addFrame(frame(t));
    }
  });
  int got = 0;
  int64_t imu_total = 0;
  Measurement m;
  while (got < 41 && b.waitPop(&m, std::chrono::milliseconds(2000))) {
    ++got;
    for (const auto& s : m.imu)
      if (s.t_ns <= m.frame.stamp_ns) ++imu_total;
  }
  producer.join();
  EXPECT_EQ(got, 41);
  EXPECT_EQ(imu_total, 401);  // every sample handed over exactly once up to its frame
  b.close();
  EXPECT_FALSE(b.waitPop(&m, std::chrono::milliseconds(10)));
}

// The consumer is woken only by a completed measurement (not by every IMU sample), and then at once: by the IMU
// sample that reaches the stamp, and by a time offset that moves the stamp back within the buffered IMU.
TEST(MeasurementBuffer, WaiterWakesWhenTheMeasurementCompletes) {
  using clock = std::chrono::steady_clock;
  auto waitedMs = [](MeasurementBuffer& b, const std::function<void()>& produce, bool* popped) {
    Measurement m;
    std::thread producer([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      produce();
    });
    const auto t0 = clock::now();
    *popped = b.waitPop(&m, std::chrono::milliseconds(3000));
    const double ms = std::chrono::duration<double, std::milli>(clock::now() - t0).count();
    producer.join();
    return ms;
  };
  MeasurementBuffer a;
  bool popped = false;
  const double by_imu = waitedMs(a, [&] {
    a.addFrame(frame(100));
    for (int t = 0; t <= 100; t += 5) a.addImu(imu(t));  // the last sample completes the frame
  }, &popped);
  EXPECT_TRUE(popped);
  EXPECT_LT(by_imu, 1500.0);  // woken, not timed out (3 s)

  MeasurementBuffer b;
  b.setTimeOffsetNs(20000000);  // td 20 ms: frame 100 needs IMU up to 120 ms
  for (int t = 0; t <= 110; t += 5) b.addImu(imu(t));
  b.addFrame(frame(100));
  Measurement m;
  EXPECT_FALSE(b.tryPop(&m));
  const double by_td = waitedMs(b, [&] { b.setTimeOffsetNs(5000000); }, &popped);
  EXPECT_TRUE(popped);
  EXPECT_LT(by_td, 1500.0);
}

// A restarted bag (vins_core/stamp_jump.h): a frame and IMU jumping back 10 s are queued (the old timeline is
// dropped) and the new frame pops with its own IMU; a frame 100 ms back is still refused as out of order.
TEST(MeasurementBuffer, ClockJumpBackStartsTheNewTimeline) {
  MeasurementBuffer b;
  for (int t = 20000; t <= 21000; t += 10) b.addImu(imu(t));
  b.addFrame(frame(20500));
  b.addFrame(frame(20900));  // queued behind the popped one
  Measurement m;
  ASSERT_TRUE(b.tryPop(&m));
  b.addFrame(frame(20800));  // 100 ms back: out of order
  EXPECT_EQ(b.droppedFrames(), 1);
  // Restart 10 s back: the frame first (the old IMU past it goes), then the IMU.
  b.addFrame(frame(11000));
  for (int t = 10500; t <= 11100; t += 10) b.addImu(imu(t));
  EXPECT_EQ(b.clockJumps(), 2);
  EXPECT_EQ(b.droppedImu(), 0);
  ASSERT_TRUE(b.tryPop(&m));
  EXPECT_EQ(m.frame.stamp_ns, 11000 * 1000000LL);
  ASSERT_FALSE(m.imu.empty());
  std::printf("after the jump: frame %.2f s with %zu IMU samples %.2f..%.2f s\n", m.frame.stamp_ns * 1e-9,
              m.imu.size(), m.imu.front().t_ns * 1e-9, m.imu.back().t_ns * 1e-9);
  EXPECT_EQ(m.imu.size(), 51u);  // 10.50..11.00 s (one at the stamp: none past it needed)
  EXPECT_GE(m.imu.front().t_ns, 10500 * 1000000LL);
  EXPECT_FALSE(b.tryPop(&m));  // the old-timeline frame at 20.9 s went with the jump
}

namespace {
// imu_timeout 0.2 s; IMU 0..100 ms and the frame at 50 ms popped.
void startWithImuTimeout(MeasurementBuffer* b, Measurement* m) {
  BufferLimits l;
  l.imu_timeout_ns = 200 * 1000000;
  b->setLimits(l);
  for (int t = 0; t <= 100; t += 5) b->addImu(imu(t));
  b->addFrame(frame(50));
  ASSERT_TRUE(b->tryPop(m));
}

int countEvents(const std::vector<EstimatorEvent>& ev, const std::string& name) {
  int n = 0;
  for (const auto& e : ev) n += e.event == name;
  return n;
}
}  // namespace

// Bounded queue (issue 15): the 4th waiting frame of a 3-frame bound drops the oldest, with an event; its IMU stays
// and serves the next frame, so no sample is lost.
TEST(MeasurementBuffer, FullQueueDropsTheOldestFrameAndKeepsItsImu) {
  MeasurementBuffer b;
  BufferLimits l;
  l.max_frames = 3;
  b.setLimits(l);
  for (int t = 0; t <= 20; t += 5) b.addImu(imu(t));
  Measurement m;
  b.addFrame(frame(0));
  ASSERT_TRUE(b.tryPop(&m));
  for (int t = 50; t <= 200; t += 50) b.addFrame(frame(t));  // the back end is busy: 4 frames for 3 places
  EXPECT_EQ(b.pendingFrames(), 3u);
  EXPECT_EQ(b.overflowFrames(), 1);
  EXPECT_EQ(b.droppedFrames(), 1);
  const auto ev = b.takeEvents();
  ASSERT_EQ(countEvents(ev, "queue_overflow"), 1);
  EXPECT_EQ(ev[0].stamp_ns, 50 * 1000000);
  for (int t = 25; t <= 205; t += 5) b.addImu(imu(t));
  ASSERT_TRUE(b.tryPop(&m));
  EXPECT_EQ(m.frame.stamp_ns, 100 * 1000000);
  ASSERT_EQ(m.imu.size(), 20u);  // (0, 100]: 5..100 — the dropped frame's samples included
  EXPECT_EQ(m.imu.front().t_ns, 5 * 1000000);
  EXPECT_EQ(b.droppedImu(), 0);
}

// The IMU bound is a memory limit only: past it the oldest samples go, with one event per episode.
TEST(MeasurementBuffer, ImuMemoryLimitDropsTheOldestSamplesWithOneEvent) {
  MeasurementBuffer b;
  BufferLimits l;
  l.max_imu = 100;
  b.setLimits(l);
  for (int t = 0; t < 1000; t += 5) b.addImu(imu(t));  // 200 samples, no frame to take them
  EXPECT_EQ(b.pendingImu(), 100u);
  EXPECT_EQ(b.droppedImu(), 100);
  EXPECT_EQ(countEvents(b.takeEvents(), "imu_overflow"), 1);
}

// IMU outage: a frame 0.25 s past the last sample (> imu_timeout 0.2 s) declares it; the frames waiting past the
// last sample and every frame until the IMU returns are dropped with events, and the first frame after the return
// is marked imu_restart with only the new IMU.
TEST(MeasurementBuffer, ImuOutageDropsFramesAndMarksTheFirstFrameAfterTheReturn) {
  MeasurementBuffer b;
  Measurement m;
  startWithImuTimeout(&b, &m);
  EXPECT_FALSE(m.imu_restart);
  for (int t = 150; t <= 550; t += 50) b.addFrame(frame(t));  // IMU stopped at 100 ms
  EXPECT_TRUE(b.imuOut());
  EXPECT_EQ(b.pendingFrames(), 0u);   // 150..300 waited, then went with the declaration at 350
  EXPECT_EQ(b.outageFrames(), 9);
  EXPECT_FALSE(b.tryPop(&m));
  for (int t = 600; t <= 700; t += 5) b.addImu(imu(t));  // back at 600 ms
  b.addFrame(frame(580));  // late frame from inside the hole
  b.addFrame(frame(650));
  EXPECT_FALSE(b.imuOut());
  EXPECT_EQ(b.outageFrames(), 10);
  ASSERT_TRUE(b.tryPop(&m));
  EXPECT_EQ(m.frame.stamp_ns, 650 * 1000000);
  EXPECT_TRUE(m.imu_restart);
  EXPECT_GE(m.imu.front().t_ns, 600 * 1000000);  // nothing from before the hole
  const auto ev = b.takeEvents();
  EXPECT_EQ(countEvents(ev, "imu_outage"), 1);
  EXPECT_EQ(countEvents(ev, "imu_outage_end"), 1);
  EXPECT_EQ(b.imuOutages(), 1);
  b.addFrame(frame(700));
  ASSERT_TRUE(b.tryPop(&m));
  EXPECT_FALSE(m.imu_restart);
}

// A hole longer than imu_timeout seen only when the IMU returns (no frame inside it, e.g. a paused bag) restarts too.
TEST(MeasurementBuffer, ImuHoleWithoutFramesStillMarksTheRestart) {
  MeasurementBuffer b;
  Measurement m;
  startWithImuTimeout(&b, &m);
  for (int t = 400; t <= 500; t += 5) b.addImu(imu(t));
  b.addFrame(frame(450));
  ASSERT_TRUE(b.tryPop(&m));
  EXPECT_TRUE(m.imu_restart);
  EXPECT_EQ(b.imuOutages(), 1);
  EXPECT_EQ(b.outageFrames(), 0);
}

// Frame-stamp latency (issue 15): a frame's capture time is when the IMU stream reached its stamp + td, or its own
// arrival if that came first; on any clock of the stamps (here stamps in ms, arrivals 1000 s later in ns).
TEST(MeasurementBuffer, CaptureTimeIsWhenTheImuStreamReachedTheStamp) {
  const int64_t wall0 = 1000000000000;  // arrival = wall0 + stamp + 2 ms of transport
  auto arrival = [&](int64_t t_ms) { return wall0 + (t_ms + 2) * 1000000; };
  MeasurementBuffer b;
  b.setTimeOffsetNs(3 * 1000000);
  for (int t = 0; t <= 60; t += 5) b.addImu(imu(t), arrival(t));
  b.addFrame(frame(0), arrival(0) + 9 * 1000000);   // 9 ms of front end after IMU time 3 ms (sample at 5 ms)
  b.addFrame(frame(22), arrival(22) + 4 * 1000000);  // IMU time 25 ms: the sample at 25 ms arrived first
  b.addFrame(frame(70), arrival(70) - 1 * 1000000);  // ahead of the IMU (73 ms not yet reached): its own arrival
  Measurement m;
  ASSERT_TRUE(b.tryPop(&m));
  EXPECT_EQ(m.capture_ns, arrival(5));
  EXPECT_EQ(m.arrival_ns, arrival(0) + 9 * 1000000);
  ASSERT_TRUE(b.tryPop(&m));
  EXPECT_EQ(m.capture_ns, arrival(25));
  for (int t = 65; t <= 80; t += 5) b.addImu(imu(t), arrival(t));
  ASSERT_TRUE(b.tryPop(&m));
  EXPECT_EQ(m.capture_ns, arrival(70) - 1 * 1000000);
  EXPECT_EQ(m.capture_ns, m.arrival_ns);
}

// The clock holds the newest kMarks samples: older stamps are unknown, not mapped to the oldest mark.
TEST(StreamClock, ForgetsStampsOlderThanItsMarks) {
  StreamClock c;
  const int64_t n = static_cast<int64_t>(StreamClock::kMarks);
  for (int64_t k = 0; k < n + 10; ++k) c.add(10 * k, 1000 + k);
  int64_t a = 0;
  EXPECT_FALSE(c.arrivalAt(0, &a));
  EXPECT_FALSE(c.arrivalAt(95, &a));  // before the oldest held mark (100)
  ASSERT_TRUE(c.arrivalAt(100, &a));
  EXPECT_EQ(a, 1010);
  ASSERT_TRUE(c.arrivalAt(101, &a));  // the first sample at or past it
  EXPECT_EQ(a, 1011);
  EXPECT_FALSE(c.arrivalAt(10 * (n + 10), &a));  // past the newest: not reached yet
  c.add(50, 5);                                  // out of order: ignored
  ASSERT_TRUE(c.arrivalAt(10 * (n + 9), &a));
  EXPECT_EQ(a, 1000 + n + 9);
}
