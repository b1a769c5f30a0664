// The local BA's Gauss-Newton system (eq. 18) with the landmarks' inverse depths eliminated in closed form: each
// depth is a 1-dim block that shares residuals only with the camera-side blocks (poses, extrinsics, td), so its
// part of H is a scalar and the reduced camera system over poses and speed-biases is
//   S = H_cc - sum_l w_l w_l^T / h_l,   w_l = H_cl,  h_l = H_ll
// (the Schur complement that Ceres' DENSE_SCHUR forms on its generic path), assembled densely and solved by
// Cholesky. The structure is read from a built ceres::Problem, so both solvers see the same residual blocks,
// cost functions, losses and manifolds; the state is a copy (written back by the solver), as in Ceres.
#pragma once

#include <unordered_map>
#include <unordered_set>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <ceres/problem.h>

#include "vins_estimator/factors/right_tangent_cost.h"
#include "vins_estimator/marginalization.h"
#include "vins_estimator/pointer_index.h"

namespace vins_estimator {

// Residual blocks as a ceres::Problem would hold them: cost, loss and parameter blocks (params[first, first +
// count)), which blocks are constant and which have a manifold (none: Euclidean).
struct ResidualList {
  struct Item {
    const ceres::CostFunction* cost;
    const ceres::LossFunction* loss;
    int first, count;
    const RightTangentCost* right = nullptr;  // the cost's fast path, if it has one (right_tangent_cost.h)
  };
  std::vector<Item> items;
  std::vector<double*> params;
  std::unordered_set<const double*> constant;
  std::unordered_map<const double*, const ceres::Manifold*> manifolds;
};

class WindowSystem {
 public:
  struct NonZero { int row, col; double value; };  // of a PlusJacobian
  // Reads the problem's residual and parameter blocks. `eliminate`: the 1-dim blocks (inverse depths) eliminated
  // per landmark; each residual block may touch at most one of them (std::invalid_argument otherwise). Blocks no
  // residual uses and constant blocks get no column (as Ceres' preprocessor drops them).
  void setup(const ceres::Problem& problem, const std::vector<double*>& eliminate);
  // The same from a list; the blocks of `camera_order` take the first camera columns, in that order (the
  // marginalization puts the blocks it drops first).
  void setup(const ResidualList& list, const std::vector<double*>& eliminate, const std::vector<double*>& camera_order);
  int cameraOffset(const double* block) const;  // first camera column of a free, not eliminated block

  int ambientSize() const { return num_ambient_; }
  int cameraSize() const { return num_camera_; }        // tangent columns of the reduced system
  int tangentSize() const { return num_camera_ + num_landmarks_; }  // camera columns, then one per landmark
  // The user's values of the free blocks, in the state layout, and back.
  void readState(Eigen::VectorXd* x) const;
  void writeState(const Eigen::VectorXd& x) const;
  // x [+] delta (tangent) by each block's manifold; false if a manifold fails.
  bool plus(const Eigen::VectorXd& x, const Eigen::VectorXd& delta, Eigen::VectorXd* out) const;

  // Cost sum rho/2 of the free residual blocks at x; with linearize, also g = J^T r and H = J^T J (robustly
  // corrected as Ceres does) for gradient(), diagonal(), quadraticForm() and solve(). False if a block fails.
  bool evaluate(const Eigen::VectorXd& x, bool linearize, double* cost);
  // Cost of the residual blocks with constant blocks only (Ceres' fixed cost).
  double fixedCost() const { return fixed_cost_; }
  const Eigen::VectorXd& gradient() const { return g_; }  // tangent layout
  Eigen::VectorXd diagonal() const;                        // diag(J^T J)
  double quadraticForm(const Eigen::VectorXd& v) const;    // |J v|^2 = v^T H v
  // Solves (H + diag(reg)) y = g by eliminating the depths, Cholesky of the reduced camera system and back
  // substitution. False if the reduced system is not positive definite.
  bool solve(const Eigen::VectorXd& reg, Eigen::VectorXd* y);
  // The reduced camera system of the marginalization (eq. 18): S = H_cc - sum_l w_l w_l^T / h_l and
  // rhs = g_c - sum_l w_l g_l / h_l, landmarks with h_l <= eps left out (MarginalizationInfo's pseudo-inverse);
  // S full (both triangles).
  void reducedSystem(double eps, Eigen::MatrixXd* S, Eigen::VectorXd* rhs);

  // The marginalization of camera blocks out of the window (a keyframe's oldest frame, eq. 18) on this system, so
  // that the solve's last linearization serves it: the residual blocks that touch one of `drop`, and every residual
  // block of the landmarks they reach (those landmarks are marginalized too), are accumulated apart from the others
  // at each linearization; H and g stay their sum. Call after setup(); an empty `drop` ends it.
  void setMarginalized(const std::vector<double*>& drop);
  bool marginalizing() const { return marginalizing_; }
  struct MarginalBlock { double* user; int size, tangent, offset; };  // offset: camera column
  // After evaluate(x, true): the marginalization's reduced camera system over the camera columns, S = H_m -
  // sum_l w_l w_l^T / h_l and rhs = g_m - sum_l w_l g_l / h_l over its landmarks with h_l > eps (as
  // reducedSystem), S full; its dropped blocks in the order of `drop` and its kept blocks (the others its residual
  // blocks touch) in block order.
  void marginalSystem(double eps, Eigen::MatrixXd* S, Eigen::VectorXd* rhs, std::vector<MarginalBlock>* dropped,
                      std::vector<MarginalBlock>* kept);

 private:
  struct Block {  // a free parameter block
    double* user = nullptr;
    const ceres::Manifold* manifold = nullptr;
    int size = 0, tangent = 0, x_off = 0;
    int t_off = 0;  // camera column offset, or for an eliminated block its landmark index
    int pj_off = -1;  // its PlusJacobian in plus_jac_ (manifold blocks), its non-zeros in plus_nz_
    int nz_off = 0, nz_count = 0;
    bool eliminated = false;
    int pose = -1;  // pose-like blocks: index in poses_, right_map_
  };
  struct Param {     // one parameter of a residual block
    int block = -1;  // free block index, -1: constant
    double* user = nullptr;
    int size = 0;
    int w_off = -1;  // offset in its landmark's w_l (camera blocks of a landmark's residuals)
  };
  struct Residual {
    const ceres::CostFunction* cost = nullptr;
    const ceres::LossFunction* loss = nullptr;
    int num_residuals = 0, first_param = 0, num_params = 0;
    int landmark = -1;
    bool small = false;  // 2 or 4 rows, at most kMaxSmallParams blocks, each of tangent 1 or 6: linearizeSmall
    const MarginalizationFactor* prior = nullptr;  // the prior r_M without a loss: linearizePrior
    const RightTangentCost* right = nullptr;       // with small and pose_like_plus_: evaluateRight
    bool marginalized = false;  // setMarginalized: accumulated into Hm_, gm_
  };
  struct Segment { int t_off, w_off, len; };  // a contiguous run of a landmark's camera columns
  struct Landmark { int w_off = 0, w_len = 0, first_seg = 0, num_segs = 0; };

  static constexpr int kMaxSmallParams = 6;
  template <int NR>
  using SmallJac = Eigen::Matrix<double, NR, 6>;  // one block's tangent Jacobian; a 1-dim block in column 0

  void readResidual(const ResidualList& list, const ResidualList::Item& item,
                    std::vector<bool>* touched);
  void layoutColumns(const std::vector<bool>& touched, const std::vector<double*>& eliminate,
                     const std::vector<double*>& camera_order);
  void layoutLandmarks();
  // S_ and rhs_ of solve() / reducedSystem(): eps < 0: (H + diag(reg)), false if an e_l is not positive; else the
  // landmarks with e_l <= eps are left out.
  bool reduce(const Eigen::VectorXd& reg, double eps) { return reduce(Hcc_, g_, reg, eps, nullptr); }
  // The same from H (upper triangle) and g, over the landmarks with (*only)[l] (all: null).
  bool reduce(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& reg, double eps,
              const std::vector<char>* only);
  void subtractOuter(double inv, const Segment& a, const Segment& b, bool diagonal);
  bool mapPlusJacobians(const Eigen::VectorXd& x);
  bool evaluateResidual(const Residual& res, const Eigen::VectorXd& x, bool linearize, double* rho);
  // A parameter's values at x (a free block's) or its user's (a constant one), and its pose at x (null unless a
  // pose-like free block; evaluate() refreshes poses_).
  const double* paramValues(const Param& par, const Eigen::VectorXd& x) const {
    return par.block >= 0 ? x.data() + blocks_[par.block].x_off : par.user;
  }
  const RigidPose* poseOf(const Param& par) const {
    return par.block >= 0 && blocks_[par.block].pose >= 0 ? &poses_[blocks_[par.block].pose] : nullptr;
  }
  void accumulate(const Residual& res, int width);
  // The visual blocks (the bulk of the work) in fixed-size Eigen: Evaluate, tangent map, loss, J^T J.
  template <int NR>
  bool linearizeSmall(const Residual& res, const Eigen::VectorXd& x, double* rho);
  template <int NR>
  void accumulateSmall(const Residual& res, const SmallJac<NR>* J, const Eigen::Matrix<double, NR, 1>& r);
  // The prior's J^T J as D^T (J_M^T J_M) D with D the blocks' tangent Jacobians of x [-] x0 (marginalization.h).
  bool linearizePrior(const Residual& res, const Eigen::VectorXd& x, double* rho);

  std::vector<Block> blocks_;
  PointerIndex block_index_;  // free block address -> blocks_ index
  PointerIndex elim_, landmark_of_;  // setup's: the blocks to eliminate (value 1); an eliminated block's landmark
  ResidualList problem_list_;                            // setup(problem): the problem's blocks
  std::vector<Param> params_;
  std::vector<Residual> residuals_;
  std::vector<Landmark> landmarks_;
  std::vector<Segment> segments_;
  struct LandmarkCam { int t_off, block, w_off; };
  std::vector<LandmarkCam> lm_cams_;  // layoutLandmarks' scratch: landmark l's in [lm_first_cam_[l], [l + 1])
  std::vector<int> lm_first_cam_, lm_fill_;
  int num_ambient_ = 0, num_camera_ = 0, num_landmarks_ = 0;
  double fixed_cost_ = 0.0;
  // Every 7-dim manifold block's PlusJacobian is [I 0; 0 Q] (translation, then a 4x3 quaternion part), as
  // PoseManifold's is: the small path maps only the quaternion columns. Checked at each linearization.
  bool pose_like_plus_ = true;
  // The pose-like blocks at the x of the current evaluate(): RigidPose for evaluateRight, and d theta / d delta
  // (3x3), which maps a right-perturbation rotation Jacobian to the manifold's tangent (quatAmbientRotJacobian
  // times the quaternion part of the PlusJacobian; at the linearizations only).
  std::vector<RigidPose> poses_;
  std::vector<Eigen::Matrix3d> right_map_;

  // Linearization: H_cc (upper triangle), g, the depths' h_l and the w_l (all landmarks in one buffer).
  Eigen::MatrixXd Hcc_;
  Eigen::VectorXd g_, h_, w_;
  // setMarginalized: the marginalized residual blocks' part of H_cc and g (landmarks' h_l and w_l are all theirs).
  bool marginalizing_ = false;
  Eigen::MatrixXd Hm_;
  Eigen::VectorXd gm_;
  std::vector<char> lm_marginalized_;
  std::vector<int> marg_dropped_, marg_kept_;  // blocks_ indices
  // Scratch reused across blocks and updates.
  std::vector<double> jac_ambient_, plus_jac_;
  std::vector<NonZero> plus_nz_;
  std::vector<const double*> ptrs_;
  std::vector<double*> jac_ptrs_;
  std::vector<int> col_off_;
  Eigen::VectorXd r_;  // one block's residuals
  Eigen::MatrixXd Jt_;
  Eigen::MatrixXd S_;
  Eigen::VectorXd rhs_;
  Eigen::LLT<Eigen::MatrixXd, Eigen::Upper> llt_;
  std::vector<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> prior_minus_;  // linearizePrior's scratch
  std::vector<Eigen::MatrixXd> prior_d_;
  Eigen::MatrixXd prior_ad_, prior_dad_;
  Eigen::VectorXd prior_g_;
};

}  // namespace vins_estimator
