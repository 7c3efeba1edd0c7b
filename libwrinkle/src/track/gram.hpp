// Private to the tracker (weight_fit.cpp): the Gram matrix of the weight fit's stacked
// Jacobian, the one step of the per-frame cost that grows with the square of the shape count.
#pragma once

#include <Eigen/Core>

namespace wrinkle::track_detail {

/// The lower triangle of G (cols x cols) += A^T A, A the rows x cols row-major block at `a`
/// (row stride `stride` floats). With AVX2 and FMA on the CPU (asked once, at run time):
/// a register-blocked kernel over 64-row chunks (float sums in another order, fused
/// multiply-adds: the same products within float rounding); else addGramLowerEigen. The
/// upper triangle of G is left as it is.
void addGramLower(const float* a, int rows, int cols, int stride, Eigen::MatrixXf& G);
/// Eigen's symmetric rank update (selfadjointView<Lower>().rankUpdate), the portable path.
void addGramLowerEigen(const float* a, int rows, int cols, int stride, Eigen::MatrixXf& G);
/// Whether addGramLower takes the AVX2 kernel on this CPU.
bool gramUsesAvx2();

}  // namespace wrinkle::track_detail
