// Eq. 15 (multi-view DLT) and its sanity checks.
#include "vins_estimator/triangulation.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>

namespace vins_estimator {

std::string toString(TriangulationStatus s) {
  switch (s) {
    case TriangulationStatus::kOk: return "ok";
    case TriangulationStatus::kTooFewViews: return "too few views";
    case TriangulationStatus::kDegenerate: return "degenerate";
    case TriangulationStatus::kBehindCamera: return "behind camera";
    case TriangulationStatus::kDepthOutOfRange: return "depth out of range";
    case TriangulationStatus::kLowParallax: return "low parallax";
    case TriangulationStatus::kLargeReprojection: return "large reprojection error";
  }
  return "unknown";
}

Eigen::Matrix<double, 3, 4> projectionMatrix(const Eigen::Matrix3d& R_w_c, const Eigen::Vector3d& p_w_c) {
  Eigen::Matrix<double, 3, 4> P;
  P.leftCols<3>() = R_w_c.transpose();
  P.col(3) = -R_w_c.transpose() * p_w_c;
  return P;
}

bool triangulateDlt(const std::vector<TriangulationView>& views, Eigen::Vector3d* X_w) {
  if (views.size() < 2) return false;
  // Rows x m3 - m1 and y m3 - m2 for each view (eq. 15), stacked [A_1; ...; A_n].
  Eigen::MatrixXd A(2 * views.size(), 4);
  for (size_t i = 0; i < views.size(); ++i) {
    const auto& P = views[i].P;
    A.row(2 * i) = views[i].xy.x() * P.row(2) - P.row(0);
    A.row(2 * i + 1) = views[i].xy.y() * P.row(2) - P.row(1);
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  if (!X.allFinite() || std::abs(X(3)) < 1e-12) return false;
  *X_w = X.head<3>() / X(3);
  return X_w->allFinite();
}

TriangulationStatus triangulateChecked(const std::vector<TriangulationView>& views, const TriangulationChecks& c,
                                       Eigen::Vector3d* X_w) {
  if (views.size() < 2) return TriangulationStatus::kTooFewViews;
  Eigen::Vector3d X;
  if (!triangulateDlt(views, &X)) return TriangulationStatus::kDegenerate;
  // Ray parallax: the anchor ray against the widest other ray, both in the world frame.
  const Eigen::Matrix3d R0 = views[0].P.leftCols<3>();
  const Eigen::Vector3d ray0 = (R0.transpose() * views[0].xy.homogeneous()).normalized();
  double max_angle = 0.0;
  for (size_t i = 0; i < views.size(); ++i) {
    const Eigen::Vector3d p_c = views[i].P.leftCols<3>() * X + views[i].P.col(3);
    if (p_c.z() <= 0.0) return TriangulationStatus::kBehindCamera;
    if (i == 0 && (p_c.z() < c.min_depth || p_c.z() > c.max_depth)) return TriangulationStatus::kDepthOutOfRange;
    if ((p_c.head<2>() / p_c.z() - views[i].xy).norm() > c.max_reproj_norm)
      return TriangulationStatus::kLargeReprojection;
    if (i > 0) {
      const Eigen::Matrix3d Ri = views[i].P.leftCols<3>();
      const Eigen::Vector3d ray = (Ri.transpose() * views[i].xy.homogeneous()).normalized();
      max_angle = std::max(max_angle, std::acos(std::min(1.0, ray0.dot(ray))));
    }
  }
  // Rays from different centres through the same point: the angle is what fixes depth.
  if (max_angle * 180.0 / M_PI < c.min_ray_angle_deg) return TriangulationStatus::kLowParallax;
  *X_w = X;
  return TriangulationStatus::kOk;
}

}  // namespace vins_estimator
