/// \file geometry/rigid_align.hpp
/// Least-squares rigid motion between two corresponding point sets (Kabsch:
/// SVD of the cross-covariance, with the reflection case turned into a proper
/// rotation). Used by registration, template fitting and rig evaluation.
#pragma once

#include <Eigen/Geometry>

namespace wrinkle {

/// The rotation + translation T minimizing sum_i |T a_i - b_i|^2 for rows a_i of
/// A and b_i of B (same row count, >= 3 non-collinear points for a unique answer).
/// det(T.linear()) = +1. No scale.
Eigen::Isometry3d rigidAlign(const Eigen::MatrixX3d& A, const Eigen::MatrixX3d& B);

}  // namespace wrinkle
