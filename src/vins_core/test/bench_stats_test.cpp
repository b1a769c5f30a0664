// Benchmark statistics (bench_stats.h): the quantile agrees with numpy's default (linear) on hand-computed cases,
// and the JSON line keeps the key order and writes null for a non-finite value.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "vins_core/bench_stats.h"

using namespace vins_core;

TEST(BenchStats, QuantileIsLinearBetweenOrderStatistics) {
  // numpy.quantile([4, 1, 3, 2], q): 0.5 -> 2.5, 0.95 -> 3.85, 0 -> 1, 1 -> 4
  const std::vector<double> v = {4, 1, 3, 2};
  EXPECT_DOUBLE_EQ(quantile(v, 0.5), 2.5);
  EXPECT_NEAR(quantile(v, 0.95), 3.85, 1e-12);
  EXPECT_DOUBLE_EQ(quantile(v, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(quantile(v, 1.0), 4.0);
  const SeriesStats s = seriesStats(v);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_EQ(seriesStats({}).p95, 0.0);
  EXPECT_EQ(quantile({7.0}, 0.95), 7.0);
}

TEST(BenchStats, JsonLineKeepsOrderAndWritesNullForNonFinite) {
  JsonLine j;
  j.add("frames", 3).add("median_ms", 1.23456).add("ok", true).add("bad", std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(j.str(), "{\"frames\": 3, \"median_ms\": 1.2346, \"ok\": true, \"bad\": null}");
}

TEST(BenchStats, SeriesTableKeepsFirstAddOrder) {
  SeriesTable t;
  t.add("b", 1.0);
  t.add("a", 2.0);
  t.add("b", 3.0);
  ASSERT_EQ(t.names(), (std::vector<std::string>{"b", "a"}));
  EXPECT_EQ(t["b"], (std::vector<double>{1.0, 3.0}));
  EXPECT_TRUE(t["none"].empty());
}
