// Cost-function objects kept across local-BA solves (the Problem is rebuilt every update, its factors need not
// be): get() hands out the next object, re-set with the new measurement, and allocates only when the pool grows.
// The Problem must not own them (Problem::Options::cost_function_ownership = DO_NOT_TAKE_OWNERSHIP) and must be
// gone before restart() hands them out again.
#pragma once

#include <memory>
#include <utility>
#include <vector>

namespace vins_estimator {

template <class Factor>
class FactorPool {
 public:
  void restart() { used_ = 0; }
  template <class... Args>
  Factor* get(Args&&... args) {
    if (used_ == items_.size()) {
      items_.push_back(std::make_unique<Factor>(std::forward<Args>(args)...));
    } else {
      items_[used_]->set(std::forward<Args>(args)...);
    }
    return items_[used_++].get();
  }
  size_t size() const { return items_.size(); }

 private:
  std::vector<std::unique_ptr<Factor>> items_;
  size_t used_ = 0;
};

}  // namespace vins_estimator
