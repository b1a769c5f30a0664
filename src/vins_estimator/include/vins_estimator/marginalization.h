// Marginalization of old states into a linear prior (eq. 18's r_M), VINS-Mono style: collect the residual
// blocks touching the states to drop, linearize them once at the current estimate (first-estimate
// linearization point), Schur-complement the dropped blocks away and factor the resulting H into J, r.
//
// Use:
//   auto info = std::make_shared<MarginalizationInfo>();
//   info->addResidualBlock(ResidualBlockInfo(new ImuFactor(...), nullptr, {pose0, sb0, pose1, sb1}, {0, 1}));
//   ...                                   // every residual block that touches a dropped block
//   info->preMarginalize();               // evaluate residuals and Jacobians, copy the kept blocks' values
//   info->setConstantBlock(ext);          // optional: a block the local BA holds constant (fixed extrinsics)
//   info->marginalize();                  // Schur complement, then the prior factored by LDLT
//   std::vector<double*> blocks = info->getParameterBlocks(addr_shift);  // kept blocks at their new addresses
//   problem.AddResidualBlock(new MarginalizationFactor(info), nullptr, blocks);
//
// Parameter blocks are identified by address. A block of size 7 is pose-like (pose or extrinsic,
// PoseManifold): its tangent size is 6 and its delta is PoseManifold::Minus; every other block is Euclidean.
#pragma once

#include <memory>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include <Eigen/Core>
#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

namespace vins_estimator {

class WindowSystem;  // window_system.h

struct ResidualBlockInfo {
  // Takes ownership of cost_function (deleted with the MarginalizationInfo). Does NOT own loss_function
  // (may be nullptr): it must stay alive until preMarginalize() returns. drop_set holds indices into
  // parameter_blocks of the blocks to marginalize.
  ResidualBlockInfo(ceres::CostFunction* cost_function, ceres::LossFunction* loss_function,
                    std::vector<double*> parameter_blocks, std::vector<int> drop_set);
  // Shared (or non-owning, with a no-op deleter) cost function: a factor that lives in a ceres::Problem.
  ResidualBlockInfo(std::shared_ptr<ceres::CostFunction> cost_function, ceres::LossFunction* loss_function,
                    std::vector<double*> parameter_blocks, std::vector<int> drop_set);

  // Evaluate residuals and ambient Jacobians (none for the blocks in `constant`), then apply the loss the way
  // Ceres does (robust rescaling).
  void evaluate(const std::unordered_set<double*>& constant = {});

  std::shared_ptr<ceres::CostFunction> cost_function;
  ceres::LossFunction* loss_function;
  std::vector<double*> parameter_blocks;
  std::vector<int> drop_set;

  std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> jacobians;
  Eigen::VectorXd residuals;
};

class MarginalizationInfo {
 public:
  void addResidualBlock(ResidualBlockInfo info);
  // A block the solver never moves (a fixed extrinsic): it gets no column in H and is not part of the prior.
  // Must not be in any drop_set. Call before preMarginalize().
  void setConstantBlock(double* addr) { constant_.insert(addr); }
  // Linearize and reduce with the window solver's WindowSystem (ba_solver: schur): the depths eliminated per
  // landmark in closed form, the fixed-size visual path, the prior as D^T (J^T J) D; the same system as the dense
  // H to rounding (marginalization_test). Off: the dense H (the Ceres path's prior, bit for bit as before).
  void setUseWindowSystem(bool on) { use_window_system_ = on; }
  void preMarginalize();
  // Throws std::runtime_error if nothing is to be dropped or preMarginalize() was not called.
  void marginalize();
  // The information of the kept blocks with the dropped ones Schur-complemented out (eq. 18's H_rr, tangent
  // order of keep_block_idx - m), without factoring it into a prior; for the marginal covariance
  // (pose_covariance.h). Same preconditions as marginalize().
  Eigen::MatrixXd keptInformation();
  // The prior from a system that was linearized with WindowSystem::setMarginalized (the local BA's own, at its
  // solution): its marginalized landmarks already eliminated there, then the dropped camera blocks as marginalize()
  // does; the kept blocks' values at this call are the linearization point. Instead of addResidualBlock(),
  // preMarginalize() and marginalize(); std::runtime_error if nothing is dropped.
  void marginalizeSolved(WindowSystem& system);
  // The gauge anchor (gauge_anchor.h) moved the window after the linearization: p -> dR (p - p_from) + p_to,
  // q -> dR q on `poses`, v -> dR v on the velocities of `speed_biases`. The same move of the prior's linearization
  // point and Jacobian columns (J <- J A^T, A the move's rotation of each block's tangent), so that r_M keeps its
  // value at the moved states.
  void moveGauge(const Eigen::Matrix3d& dR, const Eigen::Vector3d& p_from, const Eigen::Vector3d& p_to,
                 const std::vector<const double*>& poses, const std::vector<const double*>& speed_biases);
  // Kept blocks in their prior order, mapped through addr_shift (old address -> address after the window
  // shift). Every kept block must be in addr_shift (std::out_of_range otherwise).
  std::vector<double*> getParameterBlocks(std::unordered_map<long, double*>& addr_shift);

  // Tangent sizes: 6 for pose-like (size 7) blocks, the block size otherwise.
  static int localSize(int size) { return size == 7 ? 6 : size; }

  std::vector<ResidualBlockInfo> factors;
  int m = 0;  // dropped tangent dimension
  int n = 0;  // kept tangent dimension
  // Kept blocks, in order: global size, offset in the (dropped first) tangent vector, linearization point.
  std::vector<int> keep_block_size, keep_block_idx;
  std::vector<Eigen::VectorXd> keep_block_data;
  std::vector<double*> keep_block_addr;  // addresses before the shift
  // r_M(x) = linearized_residuals + linearized_jacobians * (x [-] x0)   (eq. 18 prior)
  Eigen::MatrixXd linearized_jacobians;
  Eigen::VectorXd linearized_residuals;
  bool valid = false;  // marginalize() produced a finite prior
  // J^T J of the prior (linearized_jacobians), n x n, computed on first use after marginalize(): the window solver
  // forms the prior's part of H as D^T (J^T J) D (D: the blocks' tangent Jacobians of x [-] x0) instead of
  // multiplying out the n x n Jacobian at every linearization.
  const Eigen::MatrixXd& information() const;

 private:
  // The steps of marginalize().
  void reduce(Eigen::MatrixXd* Hrr, Eigen::VectorXd* gr);  // layout, system, Schur complement
  int layoutTangent();
  void buildSystem(int pos, Eigen::MatrixXd* H, Eigen::VectorXd* g);
  void schurComplement(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, Eigen::MatrixXd* Hrr,
                       Eigen::VectorXd* gr) const;
  void reduceByWindowSystem(Eigen::MatrixXd* Hrr, Eigen::VectorXd* gr) const;
  // Stage 2 of the Schur complement: the dropped blocks other than points (the first m - num_points_ rows of Hs).
  void eliminateDroppedBlocks(const Eigen::MatrixXd& Hs, const Eigen::VectorXd& gs, Eigen::MatrixXd* Hrr,
                              Eigen::VectorXd* gr) const;
  void factorPrior(const Eigen::MatrixXd& Hrr, const Eigen::VectorXd& gr);  // linearized_jacobians, _residuals

  std::unordered_map<double*, int> block_size_;   // every block seen
  std::unordered_map<double*, int> block_index_;  // tangent offset, dropped blocks first
  std::unordered_map<double*, Eigen::VectorXd> block_data_;
  std::vector<double*> block_order_;              // first appearance, for a deterministic layout
  std::unordered_set<double*> constant_;          // setConstantBlock()
  bool pre_marginalized_ = false;
  bool use_window_system_ = false;
  int num_points_ = 0;  // dropped 1-dim blocks eliminated first (diagonal part of H_mm)
  mutable Eigen::MatrixXd information_;  // information(): empty until asked for (single-threaded back end)
};

// The prior of eq. 18 as a Ceres cost: residual dim n, one parameter block per kept block.
class MarginalizationFactor : public ceres::CostFunction {
 public:
  explicit MarginalizationFactor(std::shared_ptr<const MarginalizationInfo> info);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  // The residuals, and for each kept pose block (size 7) d (x [-] x0) / d x (6x7) in minus_jac[i] (other entries
  // untouched); false if not finite. Evaluate's Jacobian of block i is linearized_jacobians' columns times it.
  bool evaluateDelta(double const* const* parameters, double* residuals,
                     Eigen::Matrix<double, 6, 7, Eigen::RowMajor>* minus_jac) const;
  const MarginalizationInfo& info() const { return *info_; }

 private:
  std::shared_ptr<const MarginalizationInfo> info_;
};

}  // namespace vins_estimator
