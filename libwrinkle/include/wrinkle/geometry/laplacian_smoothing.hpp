/// \file geometry/laplacian_smoothing.hpp
/// Explicit Laplacian smoothing of vertex positions (or any per-vertex field),
/// with uniform or cotangent weights, optionally restricted and feathered by
/// per-vertex weights. Used to make smooth faces from detailed scans (paper 3.1
/// when no smooth neutral is given) and after wrinkle displacement (paper 3.3,
/// "we apply Laplacian smooth operations ... smooth transitions").
///
/// One iteration: x_i <- x_i + step * w_i * (sum_j a_ij x_j / sum_j a_ij - x_i),
/// with a_ij = 1 (uniform) or (cot alpha_ij + cot beta_ij) / 2 clamped to >= 0
/// (cotangent, computed once on the input). With w_i = 1 everywhere and step s,
/// n iterations of the uniform operator low-pass the surface roughly like a
/// Gaussian of standard deviation sqrt(n * s) edge lengths.
#pragma once

#include <Eigen/Core>
#include <string>

namespace wrinkle {
/// Edge weights of the Laplacian.
enum class LaplacianWeights {
    Uniform,    ///< umbrella operator: plain average of the one-ring
    Cotangent,  ///< cotangent weights: follows the surface, less tangential drift
};
/// Options of laplacianSmooth().
struct LaplacianSmoothOptions {
    LaplacianWeights weights = LaplacianWeights::Uniform;
    int iterations = 10;         ///< number of explicit steps (0 = no change)
    double step = 0.5;           ///< step size in (0, 1]; 1 = move to the neighbour average
    bool fixBoundary = true;     ///< boundary vertices do not move (keeps open meshes from shrinking)
    double taubinMu = 0.0;       ///< > 0: Taubin lambda|mu smoothing, alternate steps with -taubinMu
                                 ///< (e.g. 0.53 with step 0.5) to avoid shrinkage; 0 = plain Laplacian
};
/// What laplacianSmooth() returns: the smoothed values and how much they moved.
struct LaplacianSmoothResult {
    Eigen::MatrixXd values;      ///< #V x C smoothed field (same shape as the input)
    double maxChange = 0;        ///< largest per-vertex displacement |x_new - x_old|
    double meanChange = 0;       ///< mean per-vertex displacement over vertices with weight > 0
    std::string report() const;
};

/// Smooths a per-vertex field (#V x C, e.g. positions #V x 3) over the mesh.
/// \param vertices   #V x 3 positions (for the cotangent weights and topology size)
/// \param triangles  #F x 3 vertex indices
/// \param field      #V x C values to smooth (usually == vertices)
/// \param vertexWeights optional #V weights in [0, 1] (empty = all 1): 0 keeps a vertex
///                   fixed, values in between feather the effect (see featherWeights()).
/// Throws InvalidInputError on size mismatches or a step outside (0, 1].
LaplacianSmoothResult laplacianSmooth(const Eigen::MatrixX3d& vertices, const Eigen::MatrixX3i& triangles,
                                      const Eigen::MatrixXd& field, const LaplacianSmoothOptions& options = {},
                                      const Eigen::VectorXd& vertexWeights = Eigen::VectorXd());

/// Convenience: smooths the positions themselves and returns them (#V x 3).
Eigen::MatrixX3d smoothPositions(const Eigen::MatrixX3d& vertices, const Eigen::MatrixX3i& triangles,
                                 const LaplacianSmoothOptions& options = {},
                                 const Eigen::VectorXd& vertexWeights = Eigen::VectorXd());

}  // namespace wrinkle
