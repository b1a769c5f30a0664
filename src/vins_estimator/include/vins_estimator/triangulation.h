// Multi-view DLT triangulation (paper 2.2, eq. 15) over any number of left and right observations, with the
// sanity checks the window needs: positive depth in every view, depth range in the anchor view, ray parallax and
// reprojection error.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace vins_estimator {

// One observation: P = [R_c_w | p_c_w] maps world points into the observing camera; xy on its normalized plane.
struct TriangulationView {
  Eigen::Matrix<double, 3, 4> P;
  Eigen::Vector2d xy;
};

struct TriangulationChecks {
  double min_depth = 0.1, max_depth = 40.0;  // [m] in the first (anchor) view
  double min_ray_angle_deg = 0.05;           // largest angle between the anchor ray and any other ray
  double max_reproj_norm = 3.0 / 460.0;      // largest reprojection error on the normalized plane
};

enum class TriangulationStatus { kOk, kTooFewViews, kDegenerate, kBehindCamera, kDepthOutOfRange, kLowParallax,
                                 kLargeReprojection };
std::string toString(TriangulationStatus s);

// Eq. 15 stacked for n views, null vector of A by SVD. Returns false when A has no clear null space or the
// homogeneous coordinate vanishes (point at infinity).
bool triangulateDlt(const std::vector<TriangulationView>& views, Eigen::Vector3d* X_w);

// DLT plus the checks; X_w is written only on kOk.
TriangulationStatus triangulateChecked(const std::vector<TriangulationView>& views, const TriangulationChecks& c,
                                       Eigen::Vector3d* X_w);

// P for a camera with pose R_w_c, p_w_c.
Eigen::Matrix<double, 3, 4> projectionMatrix(const Eigen::Matrix3d& R_w_c, const Eigen::Vector3d& p_w_c);

}  // namespace vins_estimator
