/// \file registration/nonrigid_registration.hpp
/// Cluster-rigid non-rigid registration (paper 3.1 step 1, after Huang et al.
/// 2008 [22]): the source's vertices are clustered by normal variation, each
/// cluster gets one rigid transform, and transforms of neighbouring clusters are
/// tied together, so the registered source follows the target's overall shape
/// (an expression) but cannot follow fine detail (wrinkles) that is smaller than
/// a cluster. Solved by Gauss-Newton (Levenberg damped) on Eigen sparse matrices,
/// with robust (Tukey) weights so one-sided detail such as furrows does not pull
/// the smooth surface into it.
///
/// Deformation (embedded-deformation form): cluster c has a centroid g_c, a
/// rotation R_c and a translation t_c; vertex x_i moves to
///   x_i' = sum_c w_ic (R_c (x_i - g_c) + g_c + t_c)
/// over its own cluster and the adjacent ones (weights fall off with distance to
/// g_c), so the registered surface is smooth across cluster borders.
/// Energy = data (|x_i' - y_i|^2, y_i the corresponding target point) +
/// smoothness * sum over adjacent (c, d) |R_c (g_d - g_c) + g_c + t_c - g_d - t_d|^2 +
/// landmarks * sum |x_l' - p_l|^2, each term normalized by its count.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "wrinkle/face_mesh.hpp"
#include "wrinkle/progress.hpp"

namespace wrinkle {
/// Options of registerNonrigid() (cluster-rigid registration, paper 3.1 and 4).
struct NonrigidRegistrationOptions {
    int clusters = 150;              ///< number of rigid clusters (fewer = stiffer; wrinkles need >= a few cm each)
    double normalVariation = 10.0;   ///< clustering metric: an edge costs length * (1 + normalVariation * angle between
                                     ///< its vertex normals, rad), so clusters are smaller where the surface bends
    double smoothness = 0.001;       ///< weight of the neighbouring-cluster consistency term (per pair, relative
                                     ///< to the per-vertex data term); larger = stiffer, 1 hardly bends at all
    double landmarkWeight = 10.0;    ///< weight of the landmark term (when landmarks are given)
    int iterations = 50;             ///< max Gauss-Newton iterations
    double tolerance = 1e-7;         ///< stop when the relative energy decrease is below this
    bool sharedConnectivity = true;  ///< true: target vertex i corresponds to source vertex i (paper 3.1);
                                     ///< false: closest point on the target, recomputed every iteration
    double robust = 3.0;             ///< Tukey threshold in robust residual spreads (1.4826 MAD); 0 = least squares
    bool initialRigid = true;        ///< start from the best global rigid fit (needs sharedConnectivity or landmarks)
};

/// A landmark: source vertex `vertex` should land on `target` (target mesh units).
struct RegistrationLandmark {
    int vertex = -1;
    Eigen::Vector3d target = Eigen::Vector3d::Zero();
};
/// What registerNonrigid() returns: the registered vertices, per-cluster transforms, residuals.
struct NonrigidRegistrationResult {
    Eigen::MatrixX3d vertices;                 ///< #V x 3 registered source positions
    std::vector<int> cluster;                  ///< #V cluster label per source vertex
    std::vector<Eigen::Isometry3d> transforms; ///< per cluster: x -> R (x - g) + g + t
    int numClusters = 0;
    double initialRms = 0;    ///< data residual RMS (target units) before the first iteration
    double finalRms = 0;      ///< data residual RMS after the last iteration (all vertices)
    double inlierRms = 0;     ///< RMS over vertices the robust weights kept (weight > 0.5)
    double energy = 0;        ///< final total energy
    int iterations = 0;
    bool converged = false;   ///< stopped by the tolerance, not by the iteration limit
    double seconds = 0;
    std::string report() const;
};

/// Registers `source` (e.g. a smooth neutral) onto `target` (e.g. a detailed
/// expression). With sharedConnectivity both must have the same vertex count.
/// Throws InvalidInputError on empty meshes, mismatched counts, bad options or
/// landmark indices out of range; a solve that cannot improve ends with
/// converged = false, not an exception.
NonrigidRegistrationResult registerNonrigid(const FaceMesh& source, const FaceMesh& target,
                                            const NonrigidRegistrationOptions& options = {},
                                            const std::vector<RegistrationLandmark>& landmarks = {},
                                            const ProgressCallback& progress = {});

/// The clustering alone: farthest-point seeds and nearest-seed labels on the
/// mesh graph with the normal-variation metric above. Returns #V labels in
/// [0, clusters) (fewer when the mesh has fewer vertices).
std::vector<int> clusterByNormalVariation(const Eigen::MatrixX3d& vertices, const Eigen::MatrixX3i& triangles,
                                          int clusters, double normalVariation);

}  // namespace wrinkle
