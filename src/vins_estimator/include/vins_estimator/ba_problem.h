// The local BA's residual and parameter blocks as they are added: into a ceres::Problem (ba_solver: ceres, and the
// pose covariance, which reads one), into the ResidualList the window solver reads (ba_solver: schur), or both, in
// the same order. The schur path then builds no ceres::Problem (its hash maps and per-block allocations).
#pragma once

#include <vector>

#include <ceres/problem.h>

#include "vins_estimator/factors/right_tangent_cost.h"
#include "vins_estimator/window_system.h"

namespace vins_estimator {

class BaProblem {
 public:
  // Either may be null (not both); neither is owned.
  BaProblem(ceres::Problem* problem, ResidualList* list) : problem_(problem), list_(list) {
    if (list_) {
      list_->items.clear();
      list_->params.clear();
      list_->constant.clear();
      list_->manifolds.clear();
    }
  }

  void AddParameterBlock(double* x, int size, ceres::Manifold* manifold = nullptr) {
    if (problem_) problem_->AddParameterBlock(x, size, manifold);
    if (list_ && manifold) list_->manifolds[x] = manifold;
  }
  void SetParameterBlockConstant(double* x) {
    if (problem_) problem_->SetParameterBlockConstant(x);
    if (list_) list_->constant.insert(x);
  }
  // Cost: a ceres::CostFunction; its static type tells the list whether it has the window solver's fast path
  // (right_tangent_cost.h).
  template <class Cost>
  void AddResidualBlock(Cost* cost, ceres::LossFunction* loss, double* const* blocks, int n) {
    if (problem_) problem_->AddResidualBlock(cost, loss, blocks, n);
    if (list_) {
      list_->items.push_back({cost, loss, static_cast<int>(list_->params.size()), n, rightTangentOf(cost)});
      list_->params.insert(list_->params.end(), blocks, blocks + n);
    }
  }
  template <class Cost>
  void AddResidualBlock(Cost* cost, ceres::LossFunction* loss, const std::vector<double*>& blocks) {
    AddResidualBlock(cost, loss, blocks.data(), static_cast<int>(blocks.size()));
  }
  template <class Cost, class... Blocks>
  void AddResidualBlock(Cost* cost, ceres::LossFunction* loss, double* first, Blocks*... rest) {
    double* const blocks[] = {first, rest...};
    AddResidualBlock(cost, loss, blocks, static_cast<int>(1 + sizeof...(rest)));
  }
  int NumResidualBlocks() const {
    return list_ ? static_cast<int>(list_->items.size()) : problem_->NumResidualBlocks();
  }

 private:
  ceres::Problem* problem_;
  ResidualList* list_;
};

}  // namespace vins_estimator
