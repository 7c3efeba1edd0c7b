#include "wrinkle/geometry/rigid_align.hpp"

#include <Eigen/SVD>

namespace wrinkle {

Eigen::Isometry3d rigidAlign(const Eigen::MatrixX3d& A, const Eigen::MatrixX3d& B) {
    const Eigen::RowVector3d ca = A.colwise().mean(), cb = B.colwise().mean();
    const Eigen::Matrix3d S = (A.rowwise() - ca).transpose() * (B.rowwise() - cb);
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(S, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) D(2, 2) = -1;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = svd.matrixV() * D * svd.matrixU().transpose();
    T.translation() = cb.transpose() - T.linear() * ca.transpose();
    return T;
}

}  // namespace wrinkle
