// FeatureManager on synthetic window data: keyframe decision, eq. 15 triangulation with the window poses,
// outlier removal, and the sliding-window bookkeeping (re-anchoring keeps the world point).
#include <gtest/gtest.h>

#include "sim_helpers.h"
#include "vins_estimator/feature_manager.h"

using namespace vins_estimator;

namespace {

FeatureManagerOptions options() {
  FeatureManagerOptions o;
  o.focal = 460.0;
  o.keyframe_parallax_px = 10.0;
  o.min_tracked_for_keyframe = 20;
  o.checks.max_reproj_norm = 3.0 / 460.0;
  o.outlier_reproj_px = 3.0;
  return o;
}

WindowPoses truthPoses(const vins_sim::SimData& d, const std::vector<int>& frames) {
  const auto calib = vins_sim::simCalib();
  WindowPoses w;
  for (int f : frames) {
    w.R.push_back(d.truth[f].R);
    w.p.push_back(d.truth[f].p);
  }
  w.R_b_c[0] = calib.cam0.R_b_c();
  w.p_b_c[0] = calib.cam0.p_b_c();
  w.R_b_c[1] = calib.cam1.R_b_c();
  w.p_b_c[1] = calib.cam1.p_b_c();
  return w;
}

// Landmark index of a track id (sim ids carry an epoch).
int landmarkOf(int id) { return id % vins_sim::kIdStride; }

}  // namespace

TEST(FeatureManager, KeyframeByParallaxAndTrackedCount) {
  vins_sim::SimOptions so;
  so.duration_s = 3.0;
  so.pixel_noise = 0.0;
  vins_sim::Trajectory still;
  still.moving = false;
  const auto ds = vins_sim::simulate(still, so);
  FeatureManager fm(options());
  EXPECT_TRUE(fm.addFrame(0, ds.frames[0]));  // fewer than two frames: always keyframe
  EXPECT_TRUE(fm.addFrame(1, ds.frames[1]));
  for (int k = 2; k < 6; ++k) {
    EXPECT_FALSE(fm.addFrame(k, ds.frames[k])) << "static frame " << k;
    EXPECT_NEAR(fm.lastParallaxPx(), 0.0, 1e-9);
  }
  // A frame of unseen features only: tracked count 0 < 20 -> keyframe.
  vins_core::FeatureFrame fresh = ds.frames[6];
  for (auto& f : fresh.features) f.id += 7 * vins_sim::kIdStride;
  EXPECT_TRUE(fm.addFrame(6, fresh));
  EXPECT_EQ(fm.lastTrackedCount(), 0);

  // Moving: frames 0.5 s apart move the image by more than 10 px on average.
  vins_sim::Trajectory fly;
  const auto dm = vins_sim::simulate(fly, so);
  FeatureManager fm2(options());
  fm2.addFrame(0, dm.frames[0]);
  fm2.addFrame(1, dm.frames[10]);
  EXPECT_TRUE(fm2.addFrame(2, dm.frames[11]));
  EXPECT_GT(fm2.lastParallaxPx(), 10.0);
  // ...and consecutive 20 Hz frames by less.
  FeatureManager fm3(options());
  fm3.addFrame(0, dm.frames[0]);
  fm3.addFrame(1, dm.frames[1]);
  EXPECT_FALSE(fm3.addFrame(2, dm.frames[2]));
  EXPECT_GT(fm3.lastParallaxPx(), 0.5);
  EXPECT_LT(fm3.lastParallaxPx(), 10.0);
}

TEST(FeatureManager, TriangulatesWithWindowPosesAndRemovesOutliers) {
  vins_sim::SimOptions so;
  so.duration_s = 2.0;
  so.pixel_noise = 0.5;
  const auto d = vins_sim::simulate(vins_sim::Trajectory(), so);
  const std::vector<int> frames = {0, 4, 8, 12, 16, 20};
  FeatureManager fm(options());
  for (size_t k = 0; k < frames.size(); ++k) fm.addFrame(static_cast<int>(k), d.frames[frames[k]]);
  // Corrupt one observation of one well-tracked landmark by 15 px after triangulation-time (the solve would move it).
  const WindowPoses w = truthPoses(d, frames);
  const int n_tri = fm.triangulate(w);
  EXPECT_GT(n_tri, 150);
  double sum_rel = 0;
  int n = 0;
  for (const auto& kv : fm.landmarks()) {
    if (!kv.second.triangulated) continue;
    const Eigen::Vector3d X = fm.worldPoint(kv.second, w);
    const Eigen::Vector3d& gt = d.landmarks[landmarkOf(kv.first)];
    const double depth = 1.0 / kv.second.inv_depth;
    sum_rel += (X - gt).norm() / depth;
    ++n;
  }
  std::printf("triangulated %d landmarks, mean relative error %.4f\n", n, sum_rel / n);
  EXPECT_LT(sum_rel / n, 0.03);  // measured 0.020: walls 4-8 m away, 1 s of flight, 0.5 px
  EXPECT_EQ(fm.removeOutliers(w), 0);
  // A 15 px error on two observations of one landmark makes it an outlier.
  Landmark* victim = nullptr;
  for (auto& kv : fm.landmarks())
    if (kv.second.triangulated && kv.second.obs.size() >= 4) victim = &kv.second;
  ASSERT_NE(victim, nullptr);
  const int victim_id = victim->id;
  for (size_t k = 1; k < victim->obs.size(); ++k) victim->obs[k].left.x() += 15.0 / 460.0;
  EXPECT_EQ(fm.removeOutliers(w), 1);
  EXPECT_EQ(fm.landmarks().count(victim_id), 0u);
}

TEST(FeatureManager, SlidingKeepsWorldPointsAndContiguity) {
  vins_sim::SimOptions so;
  so.duration_s = 2.0;
  so.pixel_noise = 0.0;
  const auto d = vins_sim::simulate(vins_sim::Trajectory(), so);
  const std::vector<int> frames = {0, 3, 6, 9, 12};
  FeatureManager fm(options());
  for (size_t k = 0; k < frames.size(); ++k) fm.addFrame(static_cast<int>(k), d.frames[frames[k]]);
  const WindowPoses w = truthPoses(d, frames);
  fm.triangulate(w);
  std::map<int, Eigen::Vector3d> before;
  for (const auto& kv : fm.landmarks())
    if (kv.second.triangulated) before[kv.first] = fm.worldPoint(kv.second, w);
  fm.removeOldest(&w);
  const std::vector<int> after_frames = {3, 6, 9, 12};
  const WindowPoses w2 = truthPoses(d, after_frames);
  int checked = 0;
  for (const auto& kv : fm.landmarks()) {
    const Landmark& lm = kv.second;
    EXPECT_GE(lm.start_frame, 0);
    EXPECT_LE(lm.endFrame(), 3);
    if (!lm.triangulated || !before.count(kv.first)) continue;
    EXPECT_LT((fm.worldPoint(lm, w2) - before[kv.first]).norm(), 1e-9);
    ++checked;
  }
  EXPECT_GT(checked, 100);
  // Dropping frame 2 (the second newest of four): observations shift, nothing dangles.
  fm.removeFrame(2);
  for (const auto& kv : fm.landmarks()) {
    EXPECT_LE(kv.second.endFrame(), 2);
    EXPECT_FALSE(kv.second.obs.empty());
  }
}
