#include "vins_estimator/pose_covariance.h"

#include <exception>
#include <memory>
#include <vector>

#include <Eigen/Cholesky>

#include "vins_estimator/marginalization.h"

namespace vins_estimator {

namespace {
using Mat15 = Eigen::Matrix<double, StateCovariance::kDim, StateCovariance::kDim>;

// Every residual block of the problem into a MarginalizationInfo that drops only the 1-dim blocks (the inverse
// depths, eliminated first at O(1) each); blocks the problem holds constant get no column.
void collectFactors(const ceres::Problem& problem, MarginalizationInfo* info) {
  std::vector<ceres::ResidualBlockId> ids;
  problem.GetResidualBlocks(&ids);
  std::vector<double*> blocks;
  for (ceres::ResidualBlockId id : ids) {
    problem.GetParameterBlocksForResidualBlock(id, &blocks);
    std::vector<int> drop;
    for (size_t b = 0; b < blocks.size(); ++b)
      if (problem.ParameterBlockSize(blocks[b]) == 1) drop.push_back(static_cast<int>(b));
    // The Problem owns (or pools) its factors: alias them without ownership. Evaluate() is const.
    std::shared_ptr<ceres::CostFunction> cost(
        const_cast<ceres::CostFunction*>(problem.GetCostFunctionForResidualBlock(id)), [](ceres::CostFunction*) {});
    auto* loss = const_cast<ceres::LossFunction*>(problem.GetLossFunctionForResidualBlock(id));
    info->addResidualBlock(ResidualBlockInfo(cost, loss, blocks, drop));
  }
  std::vector<double*> params;
  problem.GetParameterBlocks(&params);
  for (double* p : params)
    if (problem.IsParameterBlockConstant(p)) info->setConstantBlock(p);
}

int keptOffset(const MarginalizationInfo& info, const double* block) {
  for (size_t k = 0; k < info.keep_block_addr.size(); ++k)
    if (info.keep_block_addr[k] == block) return info.keep_block_idx[k] - info.m;
  return -1;
}
}  // namespace

StateCovariance StateCovariance::rotated(const Eigen::Matrix3d& R) const {
  StateCovariance out = *this;
  Mat15 G = Mat15::Identity();
  for (int b : {kP, kTheta, kV}) G.block<3, 3>(b, b) = R;
  out.P = G * P * G.transpose();
  return out;
}

Eigen::Matrix<double, 6, 6> StateCovariance::poseBlock() const { return P.topLeftCorner<6, 6>(); }

StateCovariance newestStateCovariance(const ceres::Problem& problem, double* oldest_pose, double* newest_pose,
                                      double* newest_speed_bias) {
  StateCovariance out;
  MarginalizationInfo info;
  Eigen::MatrixXd H;  // information of poses, speed-biases (and estimated extrinsics), depths eliminated
  try {
    collectFactors(problem, &info);
    info.preMarginalize();
    H = info.keptInformation();
  } catch (const std::exception&) {
    return out;  // no depth to eliminate or no factor: nothing to say
  }
  const int o_old = keptOffset(info, oldest_pose), o_pose = keptOffset(info, newest_pose),
            o_sb = keptOffset(info, newest_speed_bias);
  if (o_pose < 0 || o_sb < 0) return out;
  // Gauge: condition on the oldest frame's position (tangent 0..2) and yaw. The pose tangent's rotation part is
  // Ceres' EigenQuaternionManifold delta, a WORLD-frame (left) perturbation q' = [cos|d|, sin|d| d/|d|] * q, so
  // its z component (tangent 5) is the rotation about gravity. Nothing to remove when the oldest pose is constant.
  std::vector<int> sel;
  std::vector<int> where(H.rows(), -1);
  for (int i = 0; i < H.rows(); ++i) {
    const bool gauge = o_old >= 0 && ((i >= o_old && i < o_old + 3) || i == o_old + 5);
    if (gauge) continue;
    where[i] = static_cast<int>(sel.size());
    sel.push_back(i);
  }
  const int n = static_cast<int>(sel.size());
  Eigen::MatrixXd A(n, n);
  for (int c = 0; c < n; ++c)
    for (int r = 0; r < n; ++r) A(r, c) = H(sel[r], sel[c]);
  const Eigen::LLT<Eigen::MatrixXd> llt(A);
  if (llt.info() != Eigen::Success) return out;
  // Columns of the newest pose (6) and speed-bias (9): the 15x15 block of A^-1.
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(n, StateCovariance::kDim);
  for (int k = 0; k < 6; ++k) E(where[o_pose + k], k) = 1.0;
  for (int k = 0; k < 9; ++k) E(where[o_sb + k], 6 + k) = 1.0;
  const Eigen::MatrixXd X = llt.solve(E);
  Mat15 S = E.transpose() * X;
  // The quaternion delta is half the rotation vector: theta = 2 d.
  Mat15 T = Mat15::Identity();
  T.block<3, 3>(StateCovariance::kTheta, StateCovariance::kTheta) *= 2.0;
  out.P = T * (0.5 * (S + S.transpose())) * T;
  out.valid = out.P.allFinite() && (out.P.diagonal().array() > 0.0).all();
  return out;
}

}  // namespace vins_estimator
