// Gauss-Newton system of the local BA with the inverse depths eliminated per landmark (window_system.h).
#include "vins_estimator/window_system.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <ceres/cost_function.h>
#include <ceres/manifold.h>

#include "vins_estimator/math_utils.h"
#include "vins_estimator/robust_loss.h"

namespace vins_estimator {

namespace {
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
// Residual blocks with at most this many rows (the visual ones: 2 or 4) take the plain loops below: Eigen's
// dynamic-size products cost more in dispatch than in arithmetic at these sizes (measured with perf).
constexpr int kSmallRows = 4;

// C(m x n, column-major, ldc) += A^T B with A (k x m) and B (k x n) column-major.
// A == B (a diagonal block): the upper triangle only, which is all the system reads.
template <int K>
void addAtB(const double* A, int lda, const double* B, int ldb, int m, int n, double* C, int ldc) {
  const bool upper = A == B;
  for (int j = 0; j < n; ++j) {
    const double* b = B + j * ldb;
    for (int i = 0; i < (upper ? j + 1 : m); ++i) {
      const double* a = A + i * lda;
      double sum = 0.0;
      for (int r = 0; r < K; ++r) sum += a[r] * b[r];
      C[j * ldc + i] += sum;
    }
  }
}
void addAtBSmall(int k, const double* A, int lda, const double* B, int ldb, int m, int n, double* C, int ldc) {
  switch (k) {
    case 1: addAtB<1>(A, lda, B, ldb, m, n, C, ldc); break;
    case 2: addAtB<2>(A, lda, B, ldb, m, n, C, ldc); break;
    case 3: addAtB<3>(A, lda, B, ldb, m, n, C, ldc); break;
    default: addAtB<4>(A, lda, B, ldb, m, n, C, ldc); break;
  }
}
// Out (k x n, column-major, ldo) = A (k x m, row-major) * P, P given by its non-zeros (a pose's PlusJacobian
// has 15 of 42), k <= kSmallRows.
void rowTimesSparse(const double* A, int k, int m, const WindowSystem::NonZero* nz, int count, int n, double* out,
                    int ldo) {
  for (int j = 0; j < n; ++j)
    for (int r = 0; r < k; ++r) out[j * ldo + r] = 0.0;
  for (int e = 0; e < count; ++e)
    for (int r = 0; r < k; ++r) out[nz[e].col * ldo + r] += A[r * m + nz[e].row] * nz[e].value;
}
}  // namespace

void WindowSystem::setup(const ceres::Problem& problem, const std::vector<double*>& eliminate) {
  ResidualList& list = problem_list_;
  list.items.clear();
  list.params.clear();
  list.constant.clear();
  list.manifolds.clear();
  std::vector<ceres::ResidualBlockId> ids;
  problem.GetResidualBlocks(&ids);
  std::vector<double*> ptrs;
  for (ceres::ResidualBlockId id : ids) {
    problem.GetParameterBlocksForResidualBlock(id, &ptrs);
    const ceres::CostFunction* cost = problem.GetCostFunctionForResidualBlock(id);
    list.items.push_back({cost, problem.GetLossFunctionForResidualBlock(id), static_cast<int>(list.params.size()),
                          static_cast<int>(ptrs.size()), dynamic_cast<const RightTangentCost*>(cost)});
    list.params.insert(list.params.end(), ptrs.begin(), ptrs.end());
  }
  problem.GetParameterBlocks(&ptrs);
  for (double* b : ptrs) {
    if (problem.IsParameterBlockConstant(b)) list.constant.insert(b);
    if (const ceres::Manifold* m = problem.GetManifold(b)) list.manifolds.emplace(b, m);
  }
  setup(list, eliminate, {});
}

void WindowSystem::setup(const ResidualList& list, const std::vector<double*>& eliminate,
                         const std::vector<double*>& camera_order) {
  blocks_.clear();
  params_.clear();
  residuals_.clear();
  fixed_cost_ = 0.0;
  marginalizing_ = false;
  block_index_.clear(eliminate.size() + 64);
  poses_.clear();
  std::vector<bool> touched_by_landmark;
  elim_.clear(eliminate.size());
  for (const double* d : eliminate) elim_.insert(d, 1);
  for (const ResidualList::Item& item : list.items) readResidual(list, item, &touched_by_landmark);
  layoutColumns(touched_by_landmark, eliminate, camera_order);
  size_t max_jac = 0, max_res = 0, max_width = 0, max_params = 0;
  for (const Residual& res : residuals_) {
    size_t jac = 0, width = 0;
    for (int p = res.first_param; p < res.first_param + res.num_params; ++p) {
      if (params_[p].block < 0) continue;
      jac += static_cast<size_t>(res.num_residuals) * params_[p].size;
      width += blocks_[params_[p].block].tangent;
    }
    max_jac = std::max(max_jac, jac);
    max_res = std::max(max_res, static_cast<size_t>(res.num_residuals));
    max_width = std::max(max_width, width);
    max_params = std::max(max_params, static_cast<size_t>(res.num_params));
  }
  jac_ambient_.resize(max_jac);
  ptrs_.resize(max_params);
  jac_ptrs_.resize(max_params);
  col_off_.resize(max_params);
  r_.resize(max_res);
  Jt_.resize(max_res, max_width);
  right_map_.resize(poses_.size());
}

// One residual block: its free parameter blocks (new ones appended to blocks_), its fast paths; a block with
// constant parameters only goes into the fixed cost.
void WindowSystem::readResidual(const ResidualList& list, const ResidualList::Item& item,
                                std::vector<bool>* touched) {
  Residual res;
  res.cost = item.cost;
  res.loss = item.loss;
  res.num_residuals = res.cost->num_residuals();
  res.first_param = static_cast<int>(params_.size());
  res.num_params = item.count;
  int depth_block = -1, free_params = 0;
  for (int p = 0; p < item.count; ++p) {
    double* user = list.params[item.first + p];
    Param par;
    par.user = user;
    par.size = res.cost->parameter_block_sizes()[p];
    int index = block_index_.find(user);
    if (index >= 0 || !list.constant.count(user)) {
      if (index < 0) {
        Block b;
        b.user = user;
        b.size = par.size;
        const auto m = list.manifolds.find(user);
        b.manifold = m == list.manifolds.end() ? nullptr : m->second;
        b.tangent = b.manifold ? b.manifold->TangentSize() : b.size;
        b.eliminated = elim_.find(user) >= 0;
        if (b.manifold && b.size == 7 && b.tangent == 6) {
          b.pose = static_cast<int>(poses_.size());
          poses_.emplace_back();
        }
        index = static_cast<int>(blocks_.size());
        block_index_.insert(user, index);
        blocks_.push_back(b);
        touched->push_back(false);
      }
      par.block = index;
      ++free_params;
      if (blocks_[par.block].eliminated) {
        if (depth_block >= 0) throw std::invalid_argument("WindowSystem: a residual touches two eliminated blocks");
        depth_block = par.block;
      }
    }
    params_.push_back(par);
  }
  if (free_params == 0) {  // constant blocks only: Ceres' fixed cost, never linearized
    Eigen::VectorXd r(res.num_residuals);
    std::vector<const double*> cptrs(list.params.begin() + item.first, list.params.begin() + item.first + item.count);
    if (res.cost->Evaluate(cptrs.data(), r.data(), nullptr))
      fixed_cost_ += 0.5 * RobustCorrector(res.loss, r.squaredNorm()).rho0;
    params_.resize(res.first_param);
    return;
  }
  res.landmark = depth_block;  // block index for now, landmark index after the layout
  res.small = (res.num_residuals == 2 || res.num_residuals == 4) && res.num_params <= kMaxSmallParams;
  res.right = res.num_params <= kMaxSmallParams ? item.right : nullptr;  // (the visual factors have 1-6 blocks)
  // The prior: its blocks pose-like (7 -> 6, PoseManifold) or Euclidean, as MarginalizationInfo lays them out.
  res.prior = res.loss ? nullptr : dynamic_cast<const MarginalizationFactor*>(res.cost);
  for (int p = res.first_param; p < res.first_param + res.num_params; ++p) {
    if (params_[p].block < 0) {
      if (params_[p].size == 7) res.right = nullptr;  // a constant pose: the generic path builds it
      continue;
    }
    const Block& b = blocks_[params_[p].block];
    const bool pose = b.manifold && b.size == 7 && b.tangent == 6;
    res.small = res.small && (pose || (!b.manifold && (b.size == 1 || b.size == 6)));
    if (b.size == 7 && !pose) res.right = nullptr;
    if (!(b.size == 7 ? pose : !b.manifold)) res.prior = nullptr;
    if (depth_block >= 0) (*touched)[params_[p].block] = true;
  }
  residuals_.push_back(res);
}

// Columns: `camera_order` first (in its order), then camera blocks that landmarks touch (their Schur updates stay
// in few contiguous runs), then the rest; ambient state in block order; the landmarks in the order of `eliminate`.
void WindowSystem::layoutColumns(const std::vector<bool>& touched, const std::vector<double*>& eliminate,
                                 const std::vector<double*>& camera_order) {
  num_ambient_ = num_camera_ = 0;
  std::vector<bool> placed(blocks_.size(), false);
  auto place = [this, &placed](int b) {
    if (placed[b] || blocks_[b].eliminated) return;
    placed[b] = true;
    blocks_[b].t_off = num_camera_;
    num_camera_ += blocks_[b].tangent;
  };
  for (double* c : camera_order) {
    const int b = block_index_.find(c);
    if (b >= 0) place(b);
  }
  for (int pass = 0; pass < 2; ++pass)
    for (size_t b = 0; b < blocks_.size(); ++b)
      if (touched[b] == (pass == 0)) place(static_cast<int>(b));
  landmark_of_.clear(eliminate.size());
  for (double* d : eliminate) {
    const int b = block_index_.find(d);
    if (b < 0 || landmark_of_.find(d) >= 0) continue;  // unused (no residual) or listed twice
    blocks_[b].t_off = static_cast<int>(landmark_of_.size());
    landmark_of_.insert(d, blocks_[b].t_off);
  }
  num_landmarks_ = static_cast<int>(landmark_of_.size());
  int plus_jac = 0;
  for (Block& b : blocks_) {
    b.x_off = num_ambient_;
    num_ambient_ += b.size;
    if (b.manifold) {
      b.pj_off = plus_jac;
      plus_jac += b.size * b.tangent;
    }
  }
  plus_jac_.resize(plus_jac);
  for (Residual& res : residuals_)
    if (res.landmark >= 0) res.landmark = blocks_[res.landmark].t_off;
  layoutLandmarks();
}

// Each landmark's camera blocks sorted by column and merged into contiguous runs (segments); every parameter of
// its residuals gets its offset in w.
void WindowSystem::layoutLandmarks() {
  // Every landmark's camera blocks, bucketed by landmark in one flat buffer (setup runs per update: no container
  // per landmark), each bucket sorted by column and deduplicated.
  lm_first_cam_.assign(num_landmarks_ + 1, 0);
  for (const Residual& res : residuals_) {
    if (res.landmark < 0) continue;
    for (int p = res.first_param; p < res.first_param + res.num_params; ++p) {
      const int b = params_[p].block;
      if (b >= 0 && !blocks_[b].eliminated) ++lm_first_cam_[res.landmark + 1];
    }
  }
  for (int l = 0; l < num_landmarks_; ++l) lm_first_cam_[l + 1] += lm_first_cam_[l];
  lm_cams_.resize(lm_first_cam_[num_landmarks_]);
  std::vector<int>& fill = lm_fill_;
  fill.assign(lm_first_cam_.begin(), lm_first_cam_.end() - 1);
  for (const Residual& res : residuals_) {
    if (res.landmark < 0) continue;
    for (int p = res.first_param; p < res.first_param + res.num_params; ++p) {
      const int b = params_[p].block;
      if (b >= 0 && !blocks_[b].eliminated) lm_cams_[fill[res.landmark]++] = {blocks_[b].t_off, b, 0};
    }
  }
  landmarks_.assign(num_landmarks_, Landmark());
  segments_.clear();
  int w_total = 0, out = 0;
  for (int l = 0; l < num_landmarks_; ++l) {
    const int begin = lm_first_cam_[l], end = lm_first_cam_[l + 1];
    std::sort(lm_cams_.begin() + begin, lm_cams_.begin() + end,
              [](const LandmarkCam& a, const LandmarkCam& b) { return a.t_off < b.t_off; });
    Landmark& lm = landmarks_[l];
    lm.w_off = w_total;
    lm.first_seg = static_cast<int>(segments_.size());
    lm_first_cam_[l] = out;
    for (int k = begin; k < end; ++k) {
      if (k > begin && lm_cams_[k].block == lm_cams_[k - 1].block) continue;  // seen by several residuals
      const Block& blk = blocks_[lm_cams_[k].block];
      if (lm.num_segs > 0 && segments_.back().t_off + segments_.back().len == blk.t_off) {
        segments_.back().len += blk.tangent;
      } else {
        segments_.push_back({blk.t_off, w_total, blk.tangent});
        ++lm.num_segs;
      }
      lm_cams_[out] = lm_cams_[k];
      lm_cams_[out++].w_off = w_total;
      w_total += blk.tangent;
    }
    lm.w_len = w_total - lm.w_off;
  }
  lm_first_cam_[num_landmarks_] = out;
  for (const Residual& res : residuals_) {
    if (res.landmark < 0) continue;
    for (int p = res.first_param; p < res.first_param + res.num_params; ++p) {
      const int b = params_[p].block;
      if (b < 0 || blocks_[b].eliminated) continue;
      for (int k = lm_first_cam_[res.landmark]; k < lm_first_cam_[res.landmark + 1]; ++k)
        if (lm_cams_[k].block == b) params_[p].w_off = lm_cams_[k].w_off;
    }
  }
  w_.resize(w_total);
}

void WindowSystem::readState(Eigen::VectorXd* x) const {
  x->resize(num_ambient_);
  for (const Block& b : blocks_) std::copy(b.user, b.user + b.size, x->data() + b.x_off);
}

void WindowSystem::writeState(const Eigen::VectorXd& x) const {
  for (const Block& b : blocks_) std::copy(x.data() + b.x_off, x.data() + b.x_off + b.size, b.user);
}

bool WindowSystem::plus(const Eigen::VectorXd& x, const Eigen::VectorXd& delta, Eigen::VectorXd* out) const {
  out->resize(num_ambient_);
  for (const Block& b : blocks_) {
    const int t = b.eliminated ? num_camera_ + b.t_off : b.t_off;
    if (b.manifold) {
      if (!b.manifold->Plus(x.data() + b.x_off, delta.data() + t, out->data() + b.x_off)) return false;
    } else {
      out->segment(b.x_off, b.size) = x.segment(b.x_off, b.size) + delta.segment(t, b.size);
    }
  }
  return true;
}

// The manifold blocks' PlusJacobians at x, their non-zeros, and whether the 7-dim ones are pose-like.
bool WindowSystem::mapPlusJacobians(const Eigen::VectorXd& x) {
  plus_nz_.clear();
  pose_like_plus_ = true;
  for (Block& b : blocks_) {
    if (!b.manifold) continue;
    double* P = plus_jac_.data() + b.pj_off;
    if (!b.manifold->PlusJacobian(x.data() + b.x_off, P)) return false;
    b.nz_off = static_cast<int>(plus_nz_.size());
    for (int i = 0; i < b.size; ++i)
      for (int j = 0; j < b.tangent; ++j) {
        if (P[i * b.tangent + j] != 0.0) plus_nz_.push_back({i, j, P[i * b.tangent + j]});
        const bool translation = i < 3 && j < 3;
        if (b.size == 7 && b.tangent == 6 && (i < 3 || j < 3) && P[i * b.tangent + j] != (translation && i == j))
          pose_like_plus_ = false;
      }
    b.nz_count = static_cast<int>(plus_nz_.size()) - b.nz_off;
    if (b.pose >= 0) {
      const Eigen::Map<const Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> PJ(P);
      right_map_[b.pose].noalias() =
          quatAmbientRotJacobian(Eigen::Map<const Eigen::Quaterniond>(x.data() + b.x_off + 3)) *
          PJ.bottomRightCorner<4, 3>();
    }
  }
  return true;
}

bool WindowSystem::evaluate(const Eigen::VectorXd& x, bool linearize, double* cost) {
  for (const Block& b : blocks_)
    if (b.pose >= 0) poses_[b.pose] = RigidPose(x.data() + b.x_off);
  if (linearize) {
    if (!mapPlusJacobians(x)) return false;
    Hcc_.setZero(num_camera_, num_camera_);
    g_.setZero(tangentSize());
    h_.setZero(num_landmarks_);
    w_.setZero();
    if (marginalizing_) {
      Hm_.setZero(num_camera_, num_camera_);
      gm_.setZero(tangentSize());
    }
  }
  double sum = 0.0;
  for (const Residual& res : residuals_) {
    double rho = 0.0;
    // A marginalized block goes into Hm_, gm_: swapped in for it (O(1)), so every linearize path serves both.
    const bool apart = linearize && res.marginalized;
    if (apart) Hcc_.swap(Hm_), g_.swap(gm_);
    const bool ok = evaluateResidual(res, x, linearize, &rho);
    if (apart) Hcc_.swap(Hm_), g_.swap(gm_);
    if (!ok) return false;
    sum += rho;
  }
  if (linearize && marginalizing_) {
    Hcc_ += Hm_;
    g_ += gm_;
  }
  *cost = 0.5 * sum;
  return std::isfinite(*cost);
}

void WindowSystem::setMarginalized(const std::vector<double*>& drop) {
  marginalizing_ = false;
  marg_dropped_.clear();
  marg_kept_.clear();
  for (Residual& res : residuals_) res.marginalized = false;
  std::vector<char> dropped(blocks_.size(), 0);
  for (double* d : drop) {
    const int b = block_index_.find(d);
    if (b < 0 || blocks_[b].eliminated || dropped[b]) continue;
    dropped[b] = 1;
    marg_dropped_.push_back(b);
  }
  if (marg_dropped_.empty()) return;
  auto touchesDropped = [&](const Residual& res) {
    for (int p = res.first_param; p < res.first_param + res.num_params; ++p)
      if (params_[p].block >= 0 && dropped[params_[p].block]) return true;
    return false;
  };
  // A landmark one of whose blocks touches a dropped block (anchored in it) leaves with all its blocks.
  lm_marginalized_.assign(num_landmarks_, 0);
  for (const Residual& res : residuals_)
    if (res.landmark >= 0 && touchesDropped(res)) lm_marginalized_[res.landmark] = 1;
  std::vector<char> kept(blocks_.size(), 0);
  for (Residual& res : residuals_) {
    res.marginalized = touchesDropped(res) || (res.landmark >= 0 && lm_marginalized_[res.landmark]);
    if (!res.marginalized) continue;
    for (int p = res.first_param; p < res.first_param + res.num_params; ++p) {
      const int b = params_[p].block;
      if (b >= 0 && !blocks_[b].eliminated && !dropped[b]) kept[b] = 1;
    }
  }
  for (size_t b = 0; b < blocks_.size(); ++b)
    if (kept[b]) marg_kept_.push_back(static_cast<int>(b));
  marginalizing_ = true;
}

void WindowSystem::marginalSystem(double eps, Eigen::MatrixXd* S, Eigen::VectorXd* rhs,
                                  std::vector<MarginalBlock>* dropped, std::vector<MarginalBlock>* kept) {
  if (!marginalizing_) throw std::logic_error("WindowSystem::marginalSystem: setMarginalized() first");
  reduce(Hm_, gm_, Eigen::VectorXd::Zero(tangentSize()), eps, &lm_marginalized_);
  S_.triangularView<Eigen::StrictlyLower>() = S_.transpose();
  S->swap(S_);
  rhs->swap(rhs_);
  auto list = [this](const std::vector<int>& from, std::vector<MarginalBlock>* out) {
    out->clear();
    for (int b : from) out->push_back({blocks_[b].user, blocks_[b].size, blocks_[b].tangent, blocks_[b].t_off});
  };
  list(marg_dropped_, dropped);
  list(marg_kept_, kept);
}

// One residual block: Evaluate, the ambient Jacobians mapped to the tangent by PlusJacobian, the loss applied
// (Ceres' Corrector), then added to the system.
bool WindowSystem::evaluateResidual(const Residual& res, const Eigen::VectorXd& x, bool linearize, double* rho) {
  if (linearize && res.small && pose_like_plus_)
    return res.num_residuals == 2 ? linearizeSmall<2>(res, x, rho) : linearizeSmall<4>(res, x, rho);
  if (linearize && res.prior) return linearizePrior(res, x, rho);
  if (!linearize && res.right) {
    const RigidPose* poses[kMaxSmallParams];
    for (int p = 0; p < res.num_params; ++p) {
      ptrs_[p] = paramValues(params_[res.first_param + p], x);
      poses[p] = poseOf(params_[res.first_param + p]);
    }
    auto r = r_.head(res.num_residuals);
    if (!res.right->evaluateRight(poses, ptrs_.data(), r.data(), nullptr)) return false;
    *rho = RobustCorrector(res.loss, r.squaredNorm()).rho0;
    return true;
  }
  const int nr = res.num_residuals;
  size_t jac = 0;
  int width = 0;
  for (int p = 0; p < res.num_params; ++p) {
    const Param& par = params_[res.first_param + p];
    ptrs_[p] = paramValues(par, x);
    jac_ptrs_[p] = par.block >= 0 ? jac_ambient_.data() + jac : nullptr;
    col_off_[p] = width;
    if (par.block >= 0) {
      jac += static_cast<size_t>(nr) * par.size;
      width += blocks_[par.block].tangent;
    }
  }
  auto r = r_.head(nr);
  if (!res.cost->Evaluate(ptrs_.data(), r.data(), linearize ? jac_ptrs_.data() : nullptr)) return false;
  const RobustCorrector corrector(res.loss, r.squaredNorm());
  *rho = corrector.rho0;
  if (!linearize) return true;
  auto J = Jt_.topLeftCorner(nr, width);
  for (int p = 0; p < res.num_params; ++p) {
    const Param& par = params_[res.first_param + p];
    if (par.block < 0) continue;
    const Block& b = blocks_[par.block];
    const Eigen::Map<const RowMat> Ja(jac_ptrs_[p], nr, b.size);
    if (b.manifold && nr <= kSmallRows) {
      rowTimesSparse(jac_ptrs_[p], nr, b.size, plus_nz_.data() + b.nz_off, b.nz_count, b.tangent,
                     Jt_.data() + col_off_[p] * Jt_.rows(), static_cast<int>(Jt_.rows()));
    } else if (b.manifold) {
      J.middleCols(col_off_[p], b.tangent).noalias() =
          Ja * Eigen::Map<const RowMat>(plus_jac_.data() + b.pj_off, b.size, b.tangent);
    } else {
      J.middleCols(col_off_[p], b.size) = Ja;
    }
  }
  corrector.correctJacobian(r, J);
  corrector.correctResiduals(r);
  accumulate(res, width);
  return true;
}

template <int NR>
bool WindowSystem::linearizeSmall(const Residual& res, const Eigen::VectorXd& x, double* rho) {
  double ambient[kMaxSmallParams][NR * 7];
  const double* ptrs[kMaxSmallParams];
  double* jac_ptrs[kMaxSmallParams];
  for (int p = 0; p < res.num_params; ++p) {
    const Param& par = params_[res.first_param + p];
    ptrs[p] = paramValues(par, x);
    jac_ptrs[p] = par.block >= 0 ? ambient[p] : nullptr;
  }
  Eigen::Matrix<double, NR, 1> r;
  if (res.right) {  // pose blocks as R x 6 [J_t J_theta] (right_tangent_cost.h)
    const RigidPose* poses[kMaxSmallParams];
    for (int p = 0; p < res.num_params; ++p) poses[p] = poseOf(params_[res.first_param + p]);
    if (!res.right->evaluateRight(poses, ptrs, r.data(), jac_ptrs)) return false;
  } else if (!res.cost->Evaluate(ptrs, r.data(), jac_ptrs)) {
    return false;
  }
  const RobustCorrector corrector(res.loss, r.squaredNorm());
  *rho = corrector.rho0;
  SmallJac<NR> J[kMaxSmallParams];
  for (int p = 0; p < res.num_params; ++p) {
    const Param& par = params_[res.first_param + p];
    if (par.block < 0) continue;
    const Block& b = blocks_[par.block];
    if (res.right && b.pose >= 0) {  // [J_t J_theta M] with M = right_map_ (d theta / d tangent)
      const Eigen::Map<const Eigen::Matrix<double, NR, 6, Eigen::RowMajor>> Jr(ambient[p]);
      J[p].template leftCols<3>() = Jr.template leftCols<3>();
      J[p].template rightCols<3>().noalias() = Jr.template rightCols<3>() * right_map_[b.pose];
    } else if (b.manifold) {  // [J_t J_q] [I 0; 0 Q] (pose_like_plus_)
      const Eigen::Map<const Eigen::Matrix<double, NR, 7, Eigen::RowMajor>> Ja(ambient[p]);
      const Eigen::Map<const Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> P(plus_jac_.data() + b.pj_off);
      J[p].template leftCols<3>() = Ja.template leftCols<3>();
      J[p].template rightCols<3>().noalias() = Ja.template rightCols<4>() * P.template bottomRightCorner<4, 3>();
    } else if (b.size == 6) {
      J[p] = Eigen::Map<const Eigen::Matrix<double, NR, 6, Eigen::RowMajor>>(ambient[p]);
    } else {
      J[p].setZero();
      J[p].col(0) = Eigen::Map<const Eigen::Matrix<double, NR, 1>>(ambient[p]);
    }
    corrector.correctJacobian(r, J[p]);
  }
  corrector.correctResiduals(r);
  accumulateSmall<NR>(res, J, r);
  return true;
}

bool WindowSystem::linearizePrior(const Residual& res, const Eigen::VectorXd& x, double* rho) {
  const MarginalizationInfo& info = res.prior->info();
  const int n = res.num_residuals;
  prior_minus_.resize(res.num_params);
  prior_d_.resize(res.num_params);
  for (int p = 0; p < res.num_params; ++p) {
    const Param& par = params_[res.first_param + p];
    ptrs_[p] = paramValues(par, x);
  }
  auto r = r_.head(n);
  if (!res.prior->evaluateDelta(ptrs_.data(), r.data(), prior_minus_.data())) return false;
  *rho = r.squaredNorm();
  // D^T A D over the kept blocks (A = J_M^T J_M, layout of keep_block_idx - m): A D by column blocks, then D^T.
  const Eigen::MatrixXd& A = info.information();
  prior_ad_ = A;
  for (int p = 0; p < res.num_params; ++p) {
    const Param& par = params_[res.first_param + p];
    const int off = info.keep_block_idx[p] - info.m, len = MarginalizationInfo::localSize(par.size);
    if (par.block < 0) {
      prior_ad_.middleCols(off, len).setZero();  // constant: no column
    } else if (par.size == 7) {
      const Block& b = blocks_[par.block];
      prior_d_[p].noalias() =
          prior_minus_[p] * Eigen::Map<const Eigen::Matrix<double, 7, 6, Eigen::RowMajor>>(plus_jac_.data() + b.pj_off);
      prior_ad_.middleCols(off, len) = A.middleCols(off, len) * prior_d_[p];
    }
  }
  prior_dad_ = prior_ad_;
  prior_g_.noalias() = info.linearized_jacobians.transpose() * r;
  for (int p = 0; p < res.num_params; ++p) {
    const Param& par = params_[res.first_param + p];
    if (par.block < 0 || par.size != 7) continue;
    const int off = info.keep_block_idx[p] - info.m;
    prior_dad_.middleRows(off, 6) = prior_d_[p].transpose() * prior_ad_.middleRows(off, 6);
    prior_g_.segment(off, 6) = prior_d_[p].transpose() * prior_g_.segment(off, 6).eval();
  }
  for (int a = 0; a < res.num_params; ++a) {
    const Param& pa = params_[res.first_param + a];
    if (pa.block < 0) continue;
    const Block& ba = blocks_[pa.block];
    const int oa = info.keep_block_idx[a] - info.m;
    g_.segment(ba.t_off, ba.tangent) += prior_g_.segment(oa, ba.tangent);
    for (int b = 0; b < res.num_params; ++b) {
      const Param& pb = params_[res.first_param + b];
      if (pb.block < 0 || blocks_[pb.block].t_off < ba.t_off) continue;
      const Block& bb = blocks_[pb.block];
      Hcc_.block(ba.t_off, bb.t_off, ba.tangent, bb.tangent) +=
          prior_dad_.block(oa, info.keep_block_idx[b] - info.m, ba.tangent, bb.tangent);
    }
  }
  return true;
}

// accumulate() on fixed-size blocks: 6 columns for a pose-like (or 6-dim) block, column 0 for a 1-dim one.
template <int NR>
void WindowSystem::accumulateSmall(const Residual& res, const SmallJac<NR>* J, const Eigen::Matrix<double, NR, 1>& r) {
  for (int a = 0; a < res.num_params; ++a) {
    const Param& pa = params_[res.first_param + a];
    if (pa.block < 0) continue;
    const Block& ba = blocks_[pa.block];
    if (ba.eliminated) {
      const auto ja = J[a].col(0);
      h_(ba.t_off) += ja.squaredNorm();
      g_(num_camera_ + ba.t_off) += ja.dot(r);
      for (int b = 0; b < res.num_params; ++b) {
        const Param& pb = params_[res.first_param + b];
        if (pb.block < 0 || blocks_[pb.block].eliminated) continue;
        if (blocks_[pb.block].tangent == 6)
          w_.segment<6>(pb.w_off).noalias() += J[b].transpose() * ja;
        else
          w_(pb.w_off) += J[b].col(0).dot(ja);
      }
      continue;
    }
    const bool wide_a = ba.tangent == 6;
    if (wide_a)
      g_.segment<6>(ba.t_off).noalias() += J[a].transpose() * r;
    else
      g_(ba.t_off) += J[a].col(0).dot(r);
    for (int b = 0; b < res.num_params; ++b) {
      const Param& pb = params_[res.first_param + b];
      if (pb.block < 0 || blocks_[pb.block].eliminated || blocks_[pb.block].t_off < ba.t_off) continue;
      const int ta = ba.t_off, tb = blocks_[pb.block].t_off;
      const bool wide_b = blocks_[pb.block].tangent == 6;
      if (wide_a && wide_b)
        Hcc_.block<6, 6>(ta, tb).noalias() += J[a].transpose() * J[b];
      else if (wide_a)
        Hcc_.block<6, 1>(ta, tb).noalias() += J[a].transpose() * J[b].col(0);
      else if (wide_b)
        Hcc_.block<1, 6>(ta, tb).noalias() += J[a].col(0).transpose() * J[b];
      else
        Hcc_(ta, tb) += J[a].col(0).dot(J[b].col(0));
    }
  }
}

// J^T J and J^T r of one block into H_cc (upper blocks), h_l, w_l and g.
void WindowSystem::accumulate(const Residual& res, int width) {
  const int nr = res.num_residuals;
  const auto J = Jt_.topLeftCorner(nr, width);
  const auto r = r_.head(nr);
  for (int a = 0; a < res.num_params; ++a) {
    const Param& pa = params_[res.first_param + a];
    if (pa.block < 0) continue;
    const Block& ba = blocks_[pa.block];
    const auto Ja = J.middleCols(col_off_[a], ba.tangent);
    if (ba.eliminated) {
      const int l = ba.t_off;
      h_(l) += Ja.col(0).squaredNorm();
      g_(num_camera_ + l) += Ja.col(0).dot(r);
      for (int b = 0; b < res.num_params; ++b) {
        const Param& pb = params_[res.first_param + b];
        if (pb.block < 0 || blocks_[pb.block].eliminated) continue;
        const int tb = blocks_[pb.block].tangent, ld = static_cast<int>(Jt_.rows());
        if (nr <= kSmallRows) {
          addAtBSmall(nr, Jt_.data() + col_off_[b] * ld, ld, Jt_.data() + col_off_[a] * ld, ld, tb, 1,
                      w_.data() + pb.w_off, tb);
        } else {
          w_.segment(pb.w_off, tb).noalias() += J.middleCols(col_off_[b], tb).transpose() * Ja.col(0);
        }
      }
      continue;
    }
    g_.segment(ba.t_off, ba.tangent).noalias() += Ja.transpose() * r;
    const int ld = static_cast<int>(Jt_.rows()), ldh = static_cast<int>(Hcc_.rows());
    for (int b = 0; b < res.num_params; ++b) {
      const Param& pb = params_[res.first_param + b];
      if (pb.block < 0 || blocks_[pb.block].eliminated || blocks_[pb.block].t_off < ba.t_off) continue;
      const Block& bb = blocks_[pb.block];
      if (nr <= kSmallRows) {
        addAtBSmall(nr, Jt_.data() + col_off_[a] * ld, ld, Jt_.data() + col_off_[b] * ld, ld, ba.tangent,
                    bb.tangent, Hcc_.data() + bb.t_off * ldh + ba.t_off, ldh);
      } else {
        Hcc_.block(ba.t_off, bb.t_off, ba.tangent, bb.tangent).noalias() +=
            Ja.transpose() * J.middleCols(col_off_[b], bb.tangent);
      }
    }
  }
}

Eigen::VectorXd WindowSystem::diagonal() const {
  Eigen::VectorXd d(tangentSize());
  d << Hcc_.diagonal(), h_;
  return d;
}

double WindowSystem::quadraticForm(const Eigen::VectorXd& v) const {
  const auto vc = v.head(num_camera_);
  double q = vc.dot(Hcc_.selfadjointView<Eigen::Upper>() * vc);
  for (int l = 0; l < num_landmarks_; ++l) {
    const Landmark& lm = landmarks_[l];
    const double vl = v(num_camera_ + l);
    double wv = 0.0;
    for (int s = lm.first_seg; s < lm.first_seg + lm.num_segs; ++s) {
      const Segment& seg = segments_[s];
      wv += w_.segment(seg.w_off, seg.len).dot(vc.segment(seg.t_off, seg.len));
    }
    q += h_(l) * vl * vl + 2.0 * vl * wv;
  }
  return q;
}

int WindowSystem::cameraOffset(const double* block) const {
  const int b = block_index_.find(block);
  return b < 0 || blocks_[b].eliminated ? -1 : blocks_[b].t_off;
}

bool WindowSystem::reduce(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& reg,
                          double eps, const std::vector<char>* only) {
  S_ = H;
  S_.diagonal() += reg.head(num_camera_);
  rhs_ = g.head(num_camera_);
  // S = H_cc - sum_l w_l w_l^T / e_l (upper triangle), rhs = g_c - sum_l w_l g_l / e_l, e_l = h_l + reg_l.
  for (int l = 0; l < num_landmarks_; ++l) {
    if (only && !(*only)[l]) continue;
    const Landmark& lm = landmarks_[l];
    const double e = h_(l) + reg(num_camera_ + l);
    if (eps < 0.0 && !(e > 0.0)) return false;
    if (eps >= 0.0 && !(e > eps)) continue;
    const double inv = 1.0 / e, gl = g(num_camera_ + l);
    for (int s1 = lm.first_seg; s1 < lm.first_seg + lm.num_segs; ++s1) {
      const Segment& a = segments_[s1];
      rhs_.segment(a.t_off, a.len).noalias() -= (inv * gl) * w_.segment(a.w_off, a.len);
      for (int s2 = s1; s2 < lm.first_seg + lm.num_segs; ++s2) subtractOuter(inv, a, segments_[s2], s1 == s2);
    }
  }
  return true;
}

// S(a, b) -= inv w_a w_b^T, only the upper triangle when a is b. Plain loops: these blocks are 6 to ~60 wide and
// Eigen's dynamic-size rank update costs more in dispatch than in arithmetic here (measured with perf).
void WindowSystem::subtractOuter(double inv, const Segment& a, const Segment& b, bool diagonal) {
  const double* wa = w_.data() + a.w_off;
  const double* wb = w_.data() + b.w_off;
  const Eigen::Index ld = S_.rows();
  for (int j = 0; j < b.len; ++j) {
    const double c = inv * wb[j];
    double* col = S_.data() + (b.t_off + j) * ld + a.t_off;
    const int rows = diagonal ? j + 1 : a.len;
    for (int i = 0; i < rows; ++i) col[i] -= c * wa[i];
  }
}

void WindowSystem::reducedSystem(double eps, Eigen::MatrixXd* S, Eigen::VectorXd* rhs) {
  reduce(Eigen::VectorXd::Zero(tangentSize()), eps);
  S_.triangularView<Eigen::StrictlyLower>() = S_.transpose();
  S->swap(S_);
  rhs->swap(rhs_);
}

bool WindowSystem::solve(const Eigen::VectorXd& reg, Eigen::VectorXd* y) {
  if (!reduce(reg, -1.0)) return false;
  // Cholesky, as Ceres' dense Schur solver: a failure (not positive definite) makes Dogleg raise its mu.
  llt_.compute(S_);
  if (llt_.info() != Eigen::Success) return false;
  y->resize(tangentSize());
  y->head(num_camera_) = llt_.solve(rhs_);
  // Back substitution: y_l = (g_l - w_l^T y_c) / e_l.
  for (int l = 0; l < num_landmarks_; ++l) {
    const Landmark& lm = landmarks_[l];
    double wy = 0.0;
    for (int s = lm.first_seg; s < lm.first_seg + lm.num_segs; ++s) {
      const Segment& seg = segments_[s];
      wy += w_.segment(seg.w_off, seg.len).dot(y->segment(seg.t_off, seg.len));
    }
    (*y)(num_camera_ + l) = (g_(num_camera_ + l) - wy) / (h_(l) + reg(num_camera_ + l));
  }
  return y->allFinite();
}

}  // namespace vins_estimator
