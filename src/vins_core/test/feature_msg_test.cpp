// Round trip FeatureFrame -> sensor_msgs/PointCloud -> FeatureFrame, and refusal of malformed messages.
#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "vins_core/ros/feature_msg.h"

using vins_core::FeatureFrame;
using vins_core::FeaturePoint;

namespace {
FeatureFrame randomFrame(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> norm(-0.8, 0.8), pix(0.0, 752.0), vel(-2.0, 2.0);
  FeatureFrame f;
  f.stamp_ns = 1403715273262142976LL;
  for (int i = 0; i < n; ++i) {
    FeaturePoint p;
    p.id = 1000 * i + 7;
    p.left_norm = Eigen::Vector3d(norm(rng), norm(rng), 1.0);
    p.left_uv = Eigen::Vector2d(pix(rng), pix(rng));
    p.left_velocity = Eigen::Vector2d(vel(rng), vel(rng));
    p.has_right = (i % 3) != 0;
    if (p.has_right) {
      p.right_norm = Eigen::Vector3d(norm(rng), norm(rng), 1.0);
      p.right_uv = Eigen::Vector2d(pix(rng), pix(rng));
    }
    p.track_count = 1 + i % 17;
    f.features.push_back(p);
  }
  return f;
}
}  // namespace

TEST(FeatureMsg, RoundTripKeepsEveryFieldToFloatPrecision) {
  const FeatureFrame in = randomFrame(200, 42);
  const sensor_msgs::PointCloud msg = vins_core::encode(in);
  ASSERT_EQ(msg.points.size(), 200u);
  ASSERT_EQ(msg.channels.size(), 11u);
  EXPECT_EQ(msg.channels[0].name, "id");
  EXPECT_EQ(msg.channels[10].name, "track_count");
  EXPECT_EQ(msg.header.frame_id, "cam0");
  EXPECT_EQ(msg.header.stamp.toNSec(), static_cast<uint64_t>(in.stamp_ns));

  const FeatureFrame out = vins_core::decode(msg);
  EXPECT_EQ(out.stamp_ns, in.stamp_ns);  // nanoseconds survive exactly
  ASSERT_EQ(out.features.size(), in.features.size());
  for (size_t i = 0; i < in.features.size(); ++i) {
    const FeaturePoint& a = in.features[i];
    const FeaturePoint& b = out.features[i];
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.track_count, b.track_count);
    EXPECT_EQ(a.has_right, b.has_right);
    EXPECT_LT((a.left_norm - b.left_norm).norm(), 1e-6);
    EXPECT_LT((a.left_uv - b.left_uv).norm(), 1e-3);   // float32 of a pixel < 1000
    EXPECT_LT((a.left_velocity - b.left_velocity).norm(), 1e-6);
    EXPECT_DOUBLE_EQ(b.left_norm.z(), 1.0);
    if (a.has_right) {
      EXPECT_LT((a.right_norm - b.right_norm).norm(), 1e-6);
      EXPECT_LT((a.right_uv - b.right_uv).norm(), 1e-3);
      EXPECT_DOUBLE_EQ(b.right_norm.z(), 1.0);
    }
  }
}

TEST(FeatureMsg, EmptyFrameRoundTrips) {
  FeatureFrame in;
  in.stamp_ns = 5;
  const FeatureFrame out = vins_core::decode(vins_core::encode(in));
  EXPECT_EQ(out.stamp_ns, 5);
  EXPECT_TRUE(out.features.empty());
}

TEST(FeatureMsg, MalformedMessagesAreRefusedNamingTheChannel) {
  const sensor_msgs::PointCloud good = vins_core::encode(randomFrame(5, 1));

  sensor_msgs::PointCloud missing = good;
  missing.channels.pop_back();
  EXPECT_THROW(vins_core::decode(missing), vins_core::FeatureMsgError);

  sensor_msgs::PointCloud renamed = good;
  renamed.channels[3].name = "vx";
  try {
    vins_core::decode(renamed);
    FAIL() << "renamed channel accepted";
  } catch (const vins_core::FeatureMsgError& e) {
    EXPECT_NE(std::string(e.what()).find("velocity_x"), std::string::npos) << e.what();
  }

  sensor_msgs::PointCloud short_channel = good;
  short_channel.channels[2].values.pop_back();
  EXPECT_THROW(vins_core::decode(short_channel), vins_core::FeatureMsgError);

  sensor_msgs::PointCloud nan_value = good;
  nan_value.channels[1].values[0] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(vins_core::decode(nan_value), vins_core::FeatureMsgError);
}
