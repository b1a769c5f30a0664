// Address -> index map for the per-update layout of the window solver (window_system.h): open addressing with
// linear probing in a power-of-two table kept between updates, so that clear() and insert() allocate nothing once
// it has grown. std::unordered_map / set cost one node allocation per entry, ~800 per update there.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace vins_estimator {

class PointerIndex {
 public:
  // Empties the map, sized for about `expected` entries (it still grows past them).
  void clear(size_t expected) {
    size_t cap = 16;
    while (cap < 2 * expected) cap *= 2;
    if (cap > keys_.size()) {
      keys_.assign(cap, nullptr);
      values_.resize(cap);
    } else {
      std::fill(keys_.begin(), keys_.end(), nullptr);
    }
    size_ = 0;
  }
  // The index stored for p, or -1.
  int find(const void* p) const {
    if (keys_.empty()) return -1;
    for (size_t s = slot(p);; s = (s + 1) & (keys_.size() - 1)) {
      if (keys_[s] == p) return values_[s];
      if (!keys_[s]) return -1;
    }
  }
  // Stores p -> value unless p is there already; true if it was stored. p must not be null.
  bool insert(const void* p, int value) {
    if (2 * (size_ + 1) > keys_.size()) grow();
    for (size_t s = slot(p);; s = (s + 1) & (keys_.size() - 1)) {
      if (keys_[s] == p) return false;
      if (!keys_[s]) {
        keys_[s] = p;
        values_[s] = value;
        ++size_;
        return true;
      }
    }
  }
  size_t size() const { return size_; }

 private:
  size_t slot(const void* p) const {  // Fibonacci hashing of the address (blocks are 8-byte aligned, often adjacent)
    const uint64_t h = static_cast<uint64_t>(reinterpret_cast<uintptr_t>(p)) * 0x9E3779B97F4A7C15ULL;
    return static_cast<size_t>(h >> 32) & (keys_.size() - 1);
  }
  void grow() {
    std::vector<const void*> keys;
    std::vector<int> values;
    keys.swap(keys_);
    values.swap(values_);
    keys_.assign(keys.empty() ? 16 : 2 * keys.size(), nullptr);
    values_.resize(keys_.size());
    size_ = 0;
    for (size_t s = 0; s < keys.size(); ++s)
      if (keys[s]) insert(keys[s], values[s]);
  }

  std::vector<const void*> keys_;
  std::vector<int> values_;
  size_t size_ = 0;
};

}  // namespace vins_estimator
