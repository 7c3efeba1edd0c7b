/// \file track/nnls.hpp
/// Lawson-Hanson active-set non-negative least squares on Eigen, with an optional
/// upper bound (then the bounded-variable variant) and a warm start from a previous
/// solution (paper 4.1, Eq. 2: blendshape weights alpha_i >= 0).
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>

namespace wrinkle {

/// Options of solveNnls / solveNnlsGram.
struct NnlsOptions {
    double upperBound = std::numeric_limits<double>::infinity();  ///< x <= upperBound (inf = plain NNLS; tracker uses 1)
    int maxIterations = 0;     ///< outer + inner steps; 0 = 5 * n + 20
    double tolerance = 1e-12;  ///< KKT tolerance on the gradient, relative to max |diag(A^T A)| * max(1, |x|)
};

/// Result of the solvers.
struct NnlsResult {
    Eigen::VectorXd x;      ///< the solution, n
    int iterations = 0;     ///< solves of the free-set subproblem
    int freeCount = 0;      ///< variables strictly between the bounds at the end
    bool converged = false; ///< the KKT conditions hold within tolerance
    std::string report() const;
};

/// min 0.5 x^T G x - h^T x subject to 0 <= x <= upperBound, with G = A^T A (n x n,
/// symmetric positive semi-definite) and h = A^T b (n). `warmStart` (size n, or
/// empty) is clamped to the bounds and its free set solved first, so that a
/// previous frame's solution usually converges in one or two solves.
/// Throws InvalidInputError on size mismatch, non-finite input or a negative bound.
NnlsResult solveNnlsGram(const Eigen::MatrixXd& G, const Eigen::VectorXd& h, const NnlsOptions& options = {},
                         const Eigen::VectorXd& warmStart = Eigen::VectorXd());

/// min ||A x - b||^2, 0 <= x <= upperBound (A m x n, b m), via solveNnlsGram(A^T A, A^T b): same warm start, errors.
NnlsResult solveNnls(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const NnlsOptions& options = {},
                     const Eigen::VectorXd& warmStart = Eigen::VectorXd());

}  // namespace wrinkle
