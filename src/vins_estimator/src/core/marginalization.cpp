// Schur-complement marginalization into the linear prior r_M of eq. 18.
#include "vins_estimator/marginalization.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include "vins_estimator/factors/pose_manifold.h"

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
    : cost_function(cost), loss_function(loss), parameter_blocks(std::move(blocks)), drop_set(std::move(drop)) {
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

void ResidualBlockInfo::evaluate() {
  const std::vector<int32_t>& sizes = cost_function->parameter_block_sizes();
  residuals.resize(cost_function->num_residuals());
  jacobians.resize(sizes.size());
  std::vector<double*> jac_ptrs(sizes.size());
  for (size_t i = 0; i < sizes.size(); ++i) {
    jacobians[i].resize(cost_function->num_residuals(), sizes[i]);
    jac_ptrs[i] = jacobians[i].data();
  }
  if (!cost_function->Evaluate(parameter_blocks.data(), residuals.data(), jac_ptrs.data())) {
    residuals.setConstant(std::numeric_limits<double>::quiet_NaN());
    return;
  }
  if (!loss_function) return;
  // Same robust rescaling as Ceres' Corrector, so the prior matches what the solver saw.
  const double sq_norm = residuals.squaredNorm();
  double rho[3];
  loss_function->Evaluate(sq_norm, rho);
  const double sqrt_rho1 = std::sqrt(rho[1]);
  double residual_scaling, alpha_sq_norm;
  if (sq_norm == 0.0 || rho[2] <= 0.0) {
    residual_scaling = sqrt_rho1;
    alpha_sq_norm = 0.0;
  } else {
    const double D = 1.0 + 2.0 * sq_norm * rho[2] / rho[1];
    const double alpha = 1.0 - std::sqrt(D);
    residual_scaling = sqrt_rho1 / (1.0 - alpha);
    alpha_sq_norm = alpha / sq_norm;
  }
  for (auto& J : jacobians) J = sqrt_rho1 * (J - alpha_sq_norm * residuals * (residuals.transpose() * J));
  residuals *= residual_scaling;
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
  for (auto& f : factors) f.evaluate();
  for (double* addr : block_order_) {
    block_data_[addr] = Eigen::Map<const Eigen::VectorXd>(addr, block_size_[addr]);
  }
  pre_marginalized_ = true;
}

void MarginalizationInfo::marginalize() {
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
    if (block_index_.count(addr)) continue;
    keep_block_size.push_back(block_size_[addr]);
    keep_block_idx.push_back(pos);
    keep_block_data.push_back(block_data_[addr]);
    keep_block_addr.push_back(addr);
    pos += localSize(block_size_[addr]);
  }
  n = pos - m;

  // Gauss-Newton system of all collected blocks at the linearization point: H = J^T J, g = J^T r.
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(pos, pos);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(pos);
  std::unordered_map<double*, int> kept_index;
  for (size_t k = 0; k < keep_block_addr.size(); ++k) kept_index[keep_block_addr[k]] = keep_block_idx[k];
  auto index_of = [&](double* addr) {
    auto it = block_index_.find(addr);
    return it != block_index_.end() ? it->second : kept_index.at(addr);
  };
  // PlusJacobian of each pose-like block, once.
  std::unordered_map<double*, Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> plus_jac;
  static const PoseManifold manifold;
  for (double* addr : block_order_) {
    if (block_size_[addr] != 7) continue;
    manifold.PlusJacobian(block_data_[addr].data(), plus_jac[addr].data());
  }
  std::vector<Eigen::MatrixXd> J;
  std::vector<int> idx;
  for (const auto& f : factors) {
    const size_t nb = f.parameter_blocks.size();
    J.resize(nb);
    idx.resize(nb);
    for (size_t i = 0; i < nb; ++i) {
      double* addr = f.parameter_blocks[i];
      if (block_size_[addr] == 7) {
        J[i].noalias() = f.jacobians[i] * plus_jac[addr];
      } else {
        J[i] = f.jacobians[i];
      }
      idx[i] = index_of(addr);
    }
    // Upper blocks only (by tangent offset); mirrored below.
    for (size_t i = 0; i < nb; ++i) {
      const int si = J[i].cols();
      for (size_t j = 0; j < nb; ++j) {
        if (idx[j] < idx[i]) continue;
        H.block(idx[i], idx[j], si, J[j].cols()).noalias() += J[i].transpose() * J[j];
      }
      g.segment(idx[i], si).noalias() += J[i].transpose() * f.residuals;
    }
  }
  H.triangularView<Eigen::StrictlyLower>() = H.transpose();

  // Stage 1: points (diagonal H_pp, pseudo-inverse of each entry).
  const int L = num_points_, rest = pos - L;
  Eigen::MatrixXd Hs = H.bottomRightCorner(rest, rest);
  Eigen::VectorXd gs = g.tail(rest);
  if (L > 0) {
    const Eigen::ArrayXd d = H.diagonal().head(L).array();
    const Eigen::VectorXd d_inv = (d > kEigenEps).select(d.inverse(), 0.0).matrix();
    const Eigen::MatrixXd Hap = H.block(L, 0, rest, L);
    const Eigen::MatrixXd Hap_Dinv = Hap * d_inv.asDiagonal();
    Hs.noalias() -= Hap_Dinv * Hap.transpose();
    gs.noalias() -= Hap_Dinv * g.head(L);
  }

  // Stage 2: the other dropped blocks; their H_mm inverted through its eigen decomposition (pseudo-inverse).
  const int mb = m - L;
  Eigen::MatrixXd Hrr;
  Eigen::VectorXd gr;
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

  // Prior as a least-squares term: J^T J = Hrr, J^T r = gr.
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (Hrr + Hrr.transpose()));
  const Eigen::VectorXd ev = es.eigenvalues();
  const Eigen::VectorXd s = (ev.array() > kEigenEps).select(ev.array(), 0.0).matrix();
  const Eigen::VectorXd s_inv = (ev.array() > kEigenEps).select(ev.array().inverse(), 0.0).matrix();
  linearized_jacobians = s.cwiseSqrt().asDiagonal() * es.eigenvectors().transpose();
  linearized_residuals = s_inv.cwiseSqrt().asDiagonal() * es.eigenvectors().transpose() * gr;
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

// Eq. 18 prior: r_M = r0 + J (x [-] x0), linearized once at x0 (first estimates).
bool MarginalizationFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const int n = info_->n, m = info_->m;
  Eigen::VectorXd dx(n);
  std::vector<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> minus_jac(info_->keep_block_size.size());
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
  return r.allFinite();
}

}  // namespace vins_estimator
