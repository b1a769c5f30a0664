// PointerIndex (pointer_index.h) against std::unordered_map on the address patterns of the window solver's blocks:
// adjacent doubles (the inverse depths), 7-double strides (poses), growth past the size hint, reuse after clear().
#include <algorithm>
#include <random>
#include <unordered_map>
#include <vector>

#include <gtest/gtest.h>

#include "vins_estimator/pointer_index.h"

namespace vins_estimator {
namespace {

TEST(PointerIndex, AgreesWithUnorderedMapOverClearsAndGrowth) {
  std::vector<double> depths(3000), poses(7 * 40);
  std::mt19937 rng(5);
  PointerIndex index;
  for (int round = 0; round < 6; ++round) {
    // Round r: a size hint far below (r odd) or at the number of entries; entries in random order, some twice.
    std::vector<const double*> addr;
    const int n_depths = 200 + 500 * round;
    for (int k = 0; k < n_depths; ++k) addr.push_back(&depths[k]);
    for (int k = 0; k < 40; ++k) addr.push_back(&poses[7 * k]);
    std::shuffle(addr.begin(), addr.end(), rng);
    index.clear(round % 2 ? 10 : addr.size());
    std::unordered_map<const void*, int> ref;
    for (size_t k = 0; k < addr.size(); ++k) {
      const int v = static_cast<int>(k);
      EXPECT_EQ(index.insert(addr[k], v), ref.emplace(addr[k], v).second);
      if (k % 7 == 0) EXPECT_FALSE(index.insert(addr[k], -5));  // already there: the first value stays
    }
    ASSERT_EQ(index.size(), ref.size());
    for (const auto& [p, v] : ref) ASSERT_EQ(index.find(p), v);
    // Addresses never inserted: the depths past this round's, the middle of a pose.
    for (int k = n_depths; k < static_cast<int>(depths.size()); k += 97) EXPECT_EQ(index.find(&depths[k]), -1);
    EXPECT_EQ(index.find(&poses[3]), -1);
  }
  PointerIndex empty;
  EXPECT_EQ(empty.find(&depths[0]), -1);  // never cleared: no table yet
}

}  // namespace
}  // namespace vins_estimator
