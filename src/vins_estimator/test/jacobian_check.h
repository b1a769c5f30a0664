// Central-difference check of a cost function's Jacobians for the factor gtests: 7-dim blocks are poses, perturbed
// through the pose manifold (the ambient Jacobian times PlusJacobian is compared), other blocks in their coordinates.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include <Eigen/Core>
#include <ceres/cost_function.h>

#include "vins_estimator/factors/pose_manifold.h"

namespace vins_test {

// Largest relative error over the blocks between J_ambient * PlusJacobian and central differences of the
// residual along the manifold (Plus) or the Euclidean coordinates.
inline double maxRelativeJacobianError(const ceres::CostFunction& cost, std::vector<std::vector<double>> blocks) {
  const vins_estimator::PoseManifold manifold;
  const int nr = cost.num_residuals();
  const auto& sizes = cost.parameter_block_sizes();
  std::vector<double*> ptrs;
  for (auto& b : blocks) ptrs.push_back(b.data());
  using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  std::vector<RowMat> J(sizes.size());
  std::vector<double*> jptrs;
  for (size_t i = 0; i < sizes.size(); ++i) {
    J[i].resize(nr, sizes[i]);
    jptrs.push_back(J[i].data());
  }
  Eigen::VectorXd r(nr);
  EXPECT_TRUE(cost.Evaluate(ptrs.data(), r.data(), jptrs.data()));
  double worst = 0.0;
  const double h = 1e-6;
  for (size_t i = 0; i < sizes.size(); ++i) {
    const bool is_pose = sizes[i] == 7;
    const int local = is_pose ? 6 : sizes[i];
    Eigen::MatrixXd J_an = J[i];
    if (is_pose) {
      Eigen::Matrix<double, 7, 6, Eigen::RowMajor> P;
      manifold.PlusJacobian(blocks[i].data(), P.data());
      J_an = J[i] * P;
    }
    Eigen::MatrixXd J_num(nr, local);
    const std::vector<double> x0 = blocks[i];
    for (int k = 0; k < local; ++k) {
      Eigen::VectorXd rp(nr), rm(nr);
      for (int sgn : {1, -1}) {
        Eigen::VectorXd d = Eigen::VectorXd::Zero(local);
        d(k) = sgn * h;
        if (is_pose) {
          manifold.Plus(x0.data(), d.data(), blocks[i].data());
        } else {
          for (int c = 0; c < local; ++c) blocks[i][c] = x0[c] + d(c);
        }
        EXPECT_TRUE(cost.Evaluate(ptrs.data(), (sgn > 0 ? rp : rm).data(), nullptr));
      }
      blocks[i] = x0;
      J_num.col(k) = (rp - rm) / (2.0 * h);
    }
    const double err = (J_an - J_num).norm() / std::max(J_num.norm(), 1e-9);
    worst = std::max(worst, err);
    EXPECT_LT(err, 1e-6) << "block " << i << "\nanalytic\n" << J_an << "\nnumeric\n" << J_num;
  }
  return worst;
}

}  // namespace vins_test
