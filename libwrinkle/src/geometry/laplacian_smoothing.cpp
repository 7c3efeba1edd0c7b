#include "wrinkle/geometry/laplacian_smoothing.hpp"

#include <Eigen/Geometry>
#include <Eigen/Sparse>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "wrinkle/error.hpp"
#include "wrinkle/geometry/mesh_adjacency.hpp"

namespace wrinkle {

std::string LaplacianSmoothResult::report() const {
    std::ostringstream s;
    s << "laplacian smoothing: max change " << maxChange << ", mean change " << meanChange;
    return s.str();
}

namespace {
// Row-normalized smoothing operator A (row i sums to 1 over the neighbours of i).
Eigen::SparseMatrix<double, Eigen::RowMajor> smoothingOperator(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F,
                                                               LaplacianWeights kind) {
    const int nv = static_cast<int>(V.rows());
    std::vector<Eigen::Triplet<double>> trips;
    trips.reserve(F.rows() * 6);
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
        for (int k = 0; k < 3; ++k) {
            const int i = F(f, k), j = F(f, (k + 1) % 3), o = F(f, (k + 2) % 3);
            double w = 1.0;
            if (kind == LaplacianWeights::Cotangent) {
                const Eigen::Vector3d a = V.row(i) - V.row(o), b = V.row(j) - V.row(o);
                const double cr = a.cross(b).norm();
                w = cr > 1e-300 ? 0.5 * a.dot(b) / cr : 0.0;  // half the cotangent at the opposite corner
            }
            trips.emplace_back(i, j, w);
            trips.emplace_back(j, i, w);
        }
    }
    Eigen::SparseMatrix<double, Eigen::RowMajor> A(nv, nv);
    A.setFromTriplets(trips.begin(), trips.end());  // sums duplicates: uniform edges counted twice, fine after normalization
    if (kind == LaplacianWeights::Uniform) {
        for (int i = 0; i < nv; ++i)
            for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(A, i); it; ++it) it.valueRef() = 1.0;
    }
    for (int i = 0; i < nv; ++i) {
        double sum = 0;
        for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(A, i); it; ++it) {
            it.valueRef() = std::max(0.0, it.value());  // obtuse triangles: clamp negative cotangents
            sum += it.value();
        }
        if (sum <= 0) {  // all weights clamped away: fall back to uniform for this row
            for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(A, i); it; ++it) it.valueRef() = 1.0;
            sum = 0;
            for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(A, i); it; ++it) sum += 1.0;
        }
        if (sum > 0)
            for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(A, i); it; ++it) it.valueRef() /= sum;
    }
    return A;
}
}  // namespace

LaplacianSmoothResult laplacianSmooth(const Eigen::MatrixX3d& vertices, const Eigen::MatrixX3i& triangles,
                                      const Eigen::MatrixXd& field, const LaplacianSmoothOptions& options,
                                      const Eigen::VectorXd& vertexWeights) {
    const int nv = static_cast<int>(vertices.rows());
    if (field.rows() != nv)
        throw InvalidInputError("laplacian smoothing: field has " + std::to_string(field.rows()) + " rows, mesh has " +
                                std::to_string(nv) + " vertices");
    if (vertexWeights.size() != 0 && vertexWeights.size() != nv)
        throw InvalidInputError("laplacian smoothing: vertex weights size does not match the vertex count");
    if (!(options.step > 0 && options.step <= 1.0))
        throw InvalidInputError("laplacian smoothing: step must be in (0, 1]");
    if (options.iterations < 0) throw InvalidInputError("laplacian smoothing: iterations must be >= 0");
    if (triangles.rows() > 0 && (triangles.minCoeff() < 0 || triangles.maxCoeff() >= nv))
        throw InvalidInputError("laplacian smoothing: a triangle refers to a vertex out of range");

    Eigen::VectorXd w = vertexWeights.size() == nv ? vertexWeights.cwiseMax(0.0).cwiseMin(1.0).eval()
                                                   : Eigen::VectorXd::Ones(nv).eval();
    if (options.fixBoundary) {
        const auto boundary = boundaryVertices(triangles, nv);
        for (int i = 0; i < nv; ++i)
            if (boundary[i]) w[i] = 0;
    }
    LaplacianSmoothResult res;
    res.values = field;
    if (options.iterations == 0 || triangles.rows() == 0) return res;
    const auto A = smoothingOperator(vertices, triangles, options.weights);
    Eigen::MatrixXd X = field;
    for (int it = 0; it < options.iterations; ++it) {
        const double s = (options.taubinMu > 0 && (it % 2 == 1)) ? -options.taubinMu : options.step;
        const Eigen::MatrixXd delta = A * X - X;
        X += (s * w).asDiagonal() * delta;
    }
    const Eigen::VectorXd change = (X - field).rowwise().norm();
    res.maxChange = change.size() ? change.maxCoeff() : 0.0;
    int counted = 0;
    double sum = 0;
    for (int i = 0; i < nv; ++i)
        if (w[i] > 0) {
            sum += change[i];
            ++counted;
        }
    res.meanChange = counted ? sum / counted : 0.0;
    res.values = std::move(X);
    return res;
}

Eigen::MatrixX3d smoothPositions(const Eigen::MatrixX3d& vertices, const Eigen::MatrixX3i& triangles,
                                 const LaplacianSmoothOptions& options, const Eigen::VectorXd& vertexWeights) {
    return laplacianSmooth(vertices, triangles, vertices, options, vertexWeights).values;
}

}  // namespace wrinkle
