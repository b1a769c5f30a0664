// Schur-complement marginalization into the linear prior r_M of eq. 18.
#include "vins_estimator/marginalization.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "vins_estimator/factors/pose_manifold.h"
#include "vins_estimator/gauge_anchor.h"
#include "vins_estimator/robust_loss.h"
#include "vins_estimator/window_system.h"

namespace vins_estimator {

namespace {
constexpr double kEigenEps = 1e-8;

// Delta x [-] x0 of a pose-like block (PoseManifold::Minus), and optionally d delta / d x (6x7).
// A quaternion sign flip between x and x0 is undone first: q and -q are one rotation.
void poseDelta(const double* x, const double* x0, double* delta, double* jac) {
  double y[7];
  std::copy(x, x + 7, y);
  const Eigen::Map<const Eigen::Quaterniond> qx(x + 3), q0(x0 + 3);
  const bool flip = (qx * q0.conjugate()).w() < 0.0;
  if (flip) for (int k = 3; k < 7; ++k) y[k] = -y[k];
  static const PoseManifold manifold;
  manifold.Minus(y, x0, delta);
  if (jac) {
    Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jac);
    J = poseMinusJacobian(y, x0);
    if (flip) J.rightCols<4>() *= -1.0;
  }
}
}  // namespace

ResidualBlockInfo::ResidualBlockInfo(ceres::CostFunction* cost, ceres::LossFunction* loss,
                                     std::vector<double*> blocks, std::vector<int> drop)
    : ResidualBlockInfo(std::shared_ptr<ceres::CostFunction>(cost), loss, std::move(blocks), std::move(drop)) {}

ResidualBlockInfo::ResidualBlockInfo(std::shared_ptr<ceres::CostFunction> cost, ceres::LossFunction* loss,
                                     std::vector<double*> blocks, std::vector<int> drop)
    : cost_function(std::move(cost)), loss_function(loss), parameter_blocks(std::move(blocks)),
      drop_set(std::move(drop)) {
  if (!cost_function) throw std::invalid_argument("ResidualBlockInfo: cost_function is null");
  if (cost_function->parameter_block_sizes().size() != parameter_blocks.size()) {
    std::ostringstream os;
    os << "ResidualBlockInfo: cost function has " << cost_function->parameter_block_sizes().size()
       << " parameter blocks, got " << parameter_blocks.size();
    throw std::invalid_argument(os.str());
  }
  for (int d : drop_set) {
    if (d < 0 || d >= static_cast<int>(parameter_blocks.size()))
      throw std::invalid_argument("ResidualBlockInfo: drop_set index " + std::to_string(d) + " out of range");
  }
}

void ResidualBlockInfo::evaluate(const std::unordered_set<double*>& constant) {
  const std::vector<int32_t>& sizes = cost_function->parameter_block_sizes();
  residuals.resize(cost_function->num_residuals());
  jacobians.resize(sizes.size());
  std::vector<double*> jac_ptrs(sizes.size());
  for (size_t i = 0; i < sizes.size(); ++i) {
    const bool fixed = constant.count(parameter_blocks[i]) > 0;
    jacobians[i].resize(cost_function->num_residuals(), fixed ? 0 : sizes[i]);
    jac_ptrs[i] = fixed ? nullptr : jacobians[i].data();
  }
  if (!cost_function->Evaluate(parameter_blocks.data(), residuals.data(), jac_ptrs.data())) {
    residuals.setConstant(std::numeric_limits<double>::quiet_NaN());
    return;
  }
  if (!loss_function) return;
  // Same robust rescaling as Ceres' Corrector, so the prior matches what the solver saw.
  const RobustCorrector corrector(loss_function, residuals.squaredNorm());
  for (auto& J : jacobians) corrector.correctJacobian(residuals, J);
  corrector.correctResiduals(residuals);
}

void MarginalizationInfo::addResidualBlock(ResidualBlockInfo info) {
  const std::vector<int32_t>& sizes = info.cost_function->parameter_block_sizes();
  for (size_t i = 0; i < info.parameter_blocks.size(); ++i) {
    double* addr = info.parameter_blocks[i];
    auto it = block_size_.find(addr);
    if (it == block_size_.end()) {
      block_size_[addr] = sizes[i];
      block_order_.push_back(addr);
    } else if (it->second != sizes[i]) {
      throw std::invalid_argument("MarginalizationInfo: one parameter block used with sizes " +
                                  std::to_string(it->second) + " and " + std::to_string(sizes[i]));
    }
  }
  for (int d : info.drop_set) block_index_[info.parameter_blocks[d]] = 0;  // mark as dropped
  factors.push_back(std::move(info));
  pre_marginalized_ = false;
}

void MarginalizationInfo::preMarginalize() {
  for (double* addr : constant_) {
    if (block_index_.count(addr)) throw std::invalid_argument("MarginalizationInfo: a constant block is in a drop_set");
  }
  if (!use_window_system_)  // WindowSystem evaluates the factors itself
    for (auto& f : factors) f.evaluate(constant_);
  for (double* addr : block_order_) {
    block_data_[addr] = Eigen::Map<const Eigen::VectorXd>(addr, block_size_[addr]);
  }
  pre_marginalized_ = true;
}

void MarginalizationInfo::marginalize() {
  Eigen::MatrixXd Hrr;
  Eigen::VectorXd gr;
  reduce(&Hrr, &gr);
  factorPrior(Hrr, gr);
}

Eigen::MatrixXd MarginalizationInfo::keptInformation() {
  Eigen::MatrixXd Hrr;
  Eigen::VectorXd gr;
  reduce(&Hrr, &gr);
  return Hrr;
}

void MarginalizationInfo::reduce(Eigen::MatrixXd* Hrr, Eigen::VectorXd* gr) {
  const int pos = layoutTangent();
  if (use_window_system_) {
    reduceByWindowSystem(Hrr, gr);
    return;
  }
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
  buildSystem(pos, &H, &g);
  schurComplement(H, g, Hrr, gr);
}

// Tangent offsets of every block (dropped first, then kept) and the kept blocks' bookkeeping; returns the
// total tangent dimension m + n.
int MarginalizationInfo::layoutTangent() {
  if (!pre_marginalized_) throw std::runtime_error("MarginalizationInfo::marginalize: call preMarginalize() first");
  // Tangent layout: [point blocks | other dropped blocks | kept blocks], each in order of first appearance.
  // Point blocks are dropped 1-dim blocks (inverse depths) that never share a residual with another point:
  // their part of H_mm is diagonal, so they are eliminated first at O(1) each, and only the small rest of
  // H_mm (poses, speed-biases) goes through the eigen decomposition. Same result as one joint elimination.
  std::unordered_map<double*, bool> is_point;
  for (const auto& [addr, unused] : block_index_) is_point[addr] = block_size_[addr] == 1;
  for (const auto& f : factors) {
    std::vector<double*> pts;
    for (double* addr : f.parameter_blocks)
      if (block_index_.count(addr) && block_size_[addr] == 1) pts.push_back(addr);
    if (pts.size() > 1)
      for (double* addr : pts) is_point[addr] = false;
  }
  int pos = 0;
  for (int pass = 0; pass < 2; ++pass) {
    for (double* addr : block_order_) {
      if (!block_index_.count(addr) || is_point[addr] != (pass == 0)) continue;
      block_index_[addr] = pos;
      pos += localSize(block_size_[addr]);
    }
    if (pass == 0) num_points_ = pos;
  }
  m = pos;
  if (m == 0) throw std::runtime_error("MarginalizationInfo::marginalize: no parameter block to drop");
  keep_block_size.clear();
  keep_block_idx.clear();
  keep_block_data.clear();
  keep_block_addr.clear();
  for (double* addr : block_order_) {
    if (block_index_.count(addr) || constant_.count(addr)) continue;
    keep_block_size.push_back(block_size_[addr]);
    keep_block_idx.push_back(pos);
    keep_block_data.push_back(block_data_[addr]);
    keep_block_addr.push_back(addr);
    pos += localSize(block_size_[addr]);
  }
  n = pos - m;
  return pos;
}

// The Gauss-Newton system of every factor at the linearization point.
void MarginalizationInfo::buildSystem(int pos, Eigen::MatrixXd* H_out, Eigen::VectorXd* g_out) {
  // Gauss-Newton system of all collected blocks at the linearization point: H = J^T J, g = J^T r.
  Eigen::MatrixXd& H = *H_out;
  Eigen::VectorXd& g = *g_out;
  H = Eigen::MatrixXd::Zero(pos, pos);
  g = Eigen::VectorXd::Zero(pos);
  // Per block with columns in H (constant blocks have none), once: tangent offset and size, PlusJacobian.
  struct Column {
    int index = -1, size = 0;
    bool pose = false;
    Eigen::Matrix<double, 7, 6, Eigen::RowMajor> plus_jac;
  };
  std::unordered_map<double*, Column> column;
  for (size_t k = 0; k < keep_block_addr.size(); ++k) column[keep_block_addr[k]].index = keep_block_idx[k];
  for (const auto& [addr, index] : block_index_) column[addr].index = index;
  static const PoseManifold manifold;
  for (auto& [addr, c] : column) {
    c.size = localSize(block_size_[addr]);
    c.pose = block_size_[addr] == 7;
    if (c.pose) manifold.PlusJacobian(block_data_[addr].data(), c.plus_jac.data());
  }
  // Each factor's tangent Jacobian stacked by columns, one J^T J and J^T r, scattered into H and g by block
  // (upper blocks by offset; mirrored below).
  Eigen::MatrixXd Jf, JtJ;
  Eigen::VectorXd Jtr;
  std::vector<const Column*> cols;
  std::vector<int> off;
  for (const auto& f : factors) {
    cols.clear();
    off.clear();
    int width = 0;
    for (double* addr : f.parameter_blocks) {
      auto it = column.find(addr);
      const Column* c = it == column.end() ? nullptr : &it->second;  // absent: constant
      cols.push_back(c);
      off.push_back(width);
      if (c) width += c->size;
    }
    Jf.resize(f.residuals.size(), width);
    for (size_t b = 0; b < cols.size(); ++b) {
      if (!cols[b]) continue;
      if (cols[b]->pose) {
        Jf.middleCols(off[b], 6).noalias() = f.jacobians[b] * cols[b]->plus_jac;
      } else {
        Jf.middleCols(off[b], cols[b]->size) = f.jacobians[b];
      }
    }
    JtJ.noalias() = Jf.transpose() * Jf;
    Jtr.noalias() = Jf.transpose() * f.residuals;
    for (size_t i = 0; i < cols.size(); ++i) {
      if (!cols[i]) continue;
      const int ii = cols[i]->index, si = cols[i]->size;
      for (size_t j = 0; j < cols.size(); ++j) {
        if (!cols[j] || cols[j]->index < ii) continue;
        H.block(ii, cols[j]->index, si, cols[j]->size) += JtJ.block(off[i], off[j], si, cols[j]->size);
      }
      g.segment(ii, si) += Jtr.segment(off[i], si);
    }
  }
  H.triangularView<Eigen::StrictlyLower>() = H.transpose();
}

// Eq. 18: the dropped blocks Schur-complemented out of (H, g), points first, into the kept system (Hrr, gr).
void MarginalizationInfo::schurComplement(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, Eigen::MatrixXd* Hrr_out,
                                          Eigen::VectorXd* gr_out) const {
  const int pos = static_cast<int>(H.rows());
  // Stage 1: points (diagonal H_pp, pseudo-inverse of each entry).
  const int L = num_points_, rest = pos - L;
  Eigen::MatrixXd Hs = H.bottomRightCorner(rest, rest);
  Eigen::VectorXd gs = g.tail(rest);
  if (L > 0) {
    const Eigen::ArrayXd d = H.diagonal().head(L).array();
    const Eigen::VectorXd d_inv = (d > kEigenEps).select(d.inverse(), 0.0).matrix();
    const Eigen::MatrixXd Hap = H.block(L, 0, rest, L);
    gs.noalias() -= Hap * d_inv.asDiagonal() * g.head(L);
    // Hs -= Hap D^-1 Hap^T as a symmetric rank-L update (half the products), mirrored after.
    const Eigen::MatrixXd Hap_s = Hap * d_inv.cwiseSqrt().asDiagonal();
    Hs.selfadjointView<Eigen::Lower>().rankUpdate(Hap_s, -1.0);
    Hs.triangularView<Eigen::StrictlyUpper>() = Hs.transpose();
  }

  eliminateDroppedBlocks(Hs, gs, Hrr_out, gr_out);
}

// The factors in a WindowSystem: points eliminated (dropped 1-dim blocks, layoutTangent's first num_points_
// columns), camera columns in the tangent layout without them; then stage 2 as the dense path.
void MarginalizationInfo::reduceByWindowSystem(Eigen::MatrixXd* Hrr, Eigen::VectorXd* gr) const {
  static const PoseManifold manifold;
  ResidualList list;
  for (const auto& f : factors) {
    list.items.push_back({f.cost_function.get(), f.loss_function, static_cast<int>(list.params.size()),
                          static_cast<int>(f.parameter_blocks.size()),
                          dynamic_cast<const RightTangentCost*>(f.cost_function.get())});
    list.params.insert(list.params.end(), f.parameter_blocks.begin(), f.parameter_blocks.end());
  }
  list.constant.insert(constant_.begin(), constant_.end());
  std::vector<std::pair<int, double*>> points, dropped;
  for (const auto& [addr, index] : block_index_) (index < num_points_ ? points : dropped).push_back({index, addr});
  std::sort(points.begin(), points.end());
  std::sort(dropped.begin(), dropped.end());
  std::vector<double*> eliminate, order;
  for (const auto& p : points) eliminate.push_back(p.second);
  for (const auto& d : dropped) order.push_back(d.second);
  order.insert(order.end(), keep_block_addr.begin(), keep_block_addr.end());
  for (double* addr : order)
    if (block_size_.at(addr) == 7) list.manifolds.emplace(addr, &manifold);
  WindowSystem sys;
  sys.setup(list, eliminate, order);
  const int cams = m + n - num_points_;
  if (sys.cameraSize() != cams || sys.tangentSize() != m + n)
    throw std::logic_error("MarginalizationInfo: WindowSystem laid out another tangent space");
  Eigen::VectorXd x;
  sys.readState(&x);
  double cost = 0.0;
  if (!sys.evaluate(x, true, &cost)) {  // as a failed ResidualBlockInfo::evaluate: no usable prior
    Hrr->setConstant(n, n, std::numeric_limits<double>::quiet_NaN());
    gr->setConstant(n, std::numeric_limits<double>::quiet_NaN());
    return;
  }
  Eigen::MatrixXd S;
  Eigen::VectorXd rhs;
  sys.reducedSystem(kEigenEps, &S, &rhs);
  eliminateDroppedBlocks(S, rhs, Hrr, gr);
}

void MarginalizationInfo::marginalizeSolved(WindowSystem& system) {
  Eigen::MatrixXd S;
  Eigen::VectorXd rhs;
  std::vector<WindowSystem::MarginalBlock> dropped, kept;
  system.marginalSystem(kEigenEps, &S, &rhs, &dropped, &kept);
  // Tangent layout [dropped | kept] (points are gone: num_points_ 0), then stage 2 as the other paths.
  std::vector<int> cols;
  auto take = [&cols](const WindowSystem::MarginalBlock& b) {
    if (b.tangent != localSize(b.size)) throw std::logic_error("MarginalizationInfo: a block of an unknown manifold");
    for (int k = 0; k < b.tangent; ++k) cols.push_back(b.offset + k);
  };
  for (const auto& b : dropped) take(b);
  m = static_cast<int>(cols.size());
  if (m == 0) throw std::runtime_error("MarginalizationInfo::marginalizeSolved: no parameter block to drop");
  num_points_ = 0;
  keep_block_size.clear();
  keep_block_idx.clear();
  keep_block_data.clear();
  keep_block_addr.clear();
  for (const auto& b : kept) {
    keep_block_size.push_back(b.size);
    keep_block_idx.push_back(static_cast<int>(cols.size()));
    keep_block_data.push_back(Eigen::Map<const Eigen::VectorXd>(b.user, b.size));
    keep_block_addr.push_back(b.user);
    take(b);
  }
  n = static_cast<int>(cols.size()) - m;
  const int dim = m + n;
  Eigen::MatrixXd Hs(dim, dim);
  Eigen::VectorXd gs(dim);
  for (int j = 0; j < dim; ++j) {
    gs(j) = rhs(cols[j]);
    for (int i = 0; i < dim; ++i) Hs(i, j) = S(cols[i], cols[j]);
  }
  Eigen::MatrixXd Hrr;
  Eigen::VectorXd gr;
  eliminateDroppedBlocks(Hs, gs, &Hrr, &gr);
  factorPrior(Hrr, gr);
  pre_marginalized_ = true;
}

void MarginalizationInfo::moveGauge(const Eigen::Matrix3d& dR, const Eigen::Vector3d& p_from,
                                    const Eigen::Vector3d& p_to, const std::vector<const double*>& poses,
                                    const std::vector<const double*>& speed_biases) {
  auto listed = [](const std::vector<const double*>& v, const double* a) {
    return std::find(v.begin(), v.end(), a) != v.end();
  };
  // PoseManifold's Minus is p - p0 and log(q q0^-1): under the move both turn by dR, as does v - v0.
  auto turnColumns = [this, &dR](int off) {
    linearized_jacobians.middleCols(off, 3) = linearized_jacobians.middleCols(off, 3) * dR.transpose();
  };
  for (size_t i = 0; i < keep_block_addr.size(); ++i) {
    const int off = keep_block_idx[i] - m;
    Eigen::VectorXd& x0 = keep_block_data[i];
    if (keep_block_size[i] == 7 && listed(poses, keep_block_addr[i])) {
      movePoseBlock(dR, p_from, p_to, x0.data());  // as anchorGauge moves the window
      turnColumns(off);
      turnColumns(off + 3);
    } else if (keep_block_size[i] == 9 && listed(speed_biases, keep_block_addr[i])) {
      moveSpeedBiasBlock(dR, x0.data());
      turnColumns(off);
    }
  }
  information_.resize(0, 0);
}

void MarginalizationInfo::eliminateDroppedBlocks(const Eigen::MatrixXd& Hs, const Eigen::VectorXd& gs,
                                                 Eigen::MatrixXd* Hrr_out, Eigen::VectorXd* gr_out) const {
  // Stage 2: the other dropped blocks; their H_mm inverted through its eigen decomposition (pseudo-inverse).
  const int mb = m - num_points_;
  Eigen::MatrixXd& Hrr = *Hrr_out;
  Eigen::VectorXd& gr = *gr_out;
  if (mb > 0) {
    const Eigen::MatrixXd Hmm = 0.5 * (Hs.topLeftCorner(mb, mb) + Hs.topLeftCorner(mb, mb).transpose());
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es_m(Hmm);
    const Eigen::VectorXd ev_m = es_m.eigenvalues();
    const Eigen::VectorXd inv_ev_m = (ev_m.array() > kEigenEps).select(ev_m.array().inverse(), 0.0).matrix();
    const Eigen::MatrixXd Hmm_inv = es_m.eigenvectors() * inv_ev_m.asDiagonal() * es_m.eigenvectors().transpose();
    const Eigen::MatrixXd Hrm = Hs.block(mb, 0, n, mb);
    const Eigen::MatrixXd Hrm_inv = Hrm * Hmm_inv;
    Hrr = Hs.bottomRightCorner(n, n) - Hrm_inv * Hrm.transpose();
    gr = gs.tail(n) - Hrm_inv * gs.head(mb);
  } else {
    Hrr = Hs;
    gr = gs;
  }
}

void MarginalizationInfo::factorPrior(const Eigen::MatrixXd& Hrr, const Eigen::VectorXd& gr) {
  // Prior as a least-squares term: J^T J = Hrr, J^T r = gr. Hrr is positive semi-definite (its gauge directions
  // may be unconstrained), so it is factored by Cholesky with symmetric pivoting, P Hrr P^T = L D L^T:
  // J = sqrt(D) L^T P and r = sqrt(D)^-1 L^-1 P gr, with the rows of pivots at or below kEigenEps left at zero
  // (the directions Hrr does not constrain). Pivoting puts those pivots last, so they cannot spoil the others.
  // Same prior as an eigen decomposition (marginalization_test), at a fraction of its cost for n ~ 160.
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(0.5 * (Hrr + Hrr.transpose()));
  const Eigen::VectorXd D = ldlt.vectorD();
  const Eigen::ArrayXd keep = (D.array() > kEigenEps).cast<double>();
  const Eigen::VectorXd sqrt_d = (keep * D.array().max(0.0).sqrt()).matrix();
  const Eigen::VectorXd inv_sqrt_d = (keep / D.array().max(kEigenEps).sqrt()).matrix();
  const Eigen::PermutationMatrix<Eigen::Dynamic> P(ldlt.transpositionsP());
  const Eigen::MatrixXd U = ldlt.matrixU();  // L^T
  linearized_jacobians = sqrt_d.asDiagonal() * U * P;
  Eigen::VectorXd y = P * gr;
  ldlt.matrixL().solveInPlace(y);
  linearized_residuals = inv_sqrt_d.asDiagonal() * y;
  information_.resize(0, 0);
  valid = linearized_jacobians.allFinite() && linearized_residuals.allFinite();
}

std::vector<double*> MarginalizationInfo::getParameterBlocks(std::unordered_map<long, double*>& addr_shift) {
  std::vector<double*> out;
  out.reserve(keep_block_addr.size());
  for (double* addr : keep_block_addr) {
    auto it = addr_shift.find(reinterpret_cast<long>(addr));
    if (it == addr_shift.end()) {
      std::ostringstream os;
      os << "MarginalizationInfo::getParameterBlocks: kept block " << static_cast<const void*>(addr)
         << " (size " << block_size_[addr] << ") missing from addr_shift";
      throw std::out_of_range(os.str());
    }
    out.push_back(it->second);
  }
  return out;
}

MarginalizationFactor::MarginalizationFactor(std::shared_ptr<const MarginalizationInfo> info)
    : info_(std::move(info)) {
  if (!info_) throw std::invalid_argument("MarginalizationFactor: null MarginalizationInfo");
  for (int size : info_->keep_block_size) mutable_parameter_block_sizes()->push_back(size);
  set_num_residuals(info_->n);
}

const Eigen::MatrixXd& MarginalizationInfo::information() const {
  if (information_.rows() != n) {
    information_.setZero(n, n);
    information_.selfadjointView<Eigen::Lower>().rankUpdate(linearized_jacobians.transpose());
    information_.triangularView<Eigen::StrictlyUpper>() = information_.transpose();
  }
  return information_;
}

// Eq. 18 prior: r_M = r0 + J (x [-] x0), linearized once at x0 (first estimates).
bool MarginalizationFactor::evaluateDelta(double const* const* parameters, double* residuals,
                                          Eigen::Matrix<double, 6, 7, Eigen::RowMajor>* minus_jac) const {
  const int n = info_->n, m = info_->m;
  Eigen::VectorXd dx(n);
  for (size_t i = 0; i < info_->keep_block_size.size(); ++i) {
    const int size = info_->keep_block_size[i], idx = info_->keep_block_idx[i] - m;
    const double* x0 = info_->keep_block_data[i].data();
    if (size == 7) {
      poseDelta(parameters[i], x0, dx.data() + idx, minus_jac[i].data());
    } else {
      dx.segment(idx, size) = Eigen::Map<const Eigen::VectorXd>(parameters[i], size) -
                              Eigen::Map<const Eigen::VectorXd>(x0, size);
    }
  }
  Eigen::Map<Eigen::VectorXd> r(residuals, n);
  r = info_->linearized_residuals + info_->linearized_jacobians * dx;
  return r.allFinite();
}

bool MarginalizationFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const int n = info_->n, m = info_->m;
  std::vector<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> minus_jac(info_->keep_block_size.size());
  const bool finite = evaluateDelta(parameters, residuals, minus_jac.data());
  if (jacobians) {
    for (size_t i = 0; i < info_->keep_block_size.size(); ++i) {
      if (!jacobians[i]) continue;
      const int size = info_->keep_block_size[i], idx = info_->keep_block_idx[i] - m;
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(jacobians[i], n, size);
      const int local = MarginalizationInfo::localSize(size);
      if (size == 7) {
        J = info_->linearized_jacobians.middleCols(idx, local) * minus_jac[i];
      } else {
        J = info_->linearized_jacobians.middleCols(idx, local);
      }
    }
  }
  return finite;
}

}  // namespace vins_estimator
