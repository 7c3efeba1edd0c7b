/// \file blendshape/template_fit.hpp
/// Fitting a template face to a fused scan (paper section 4: "we then apply the
/// morphable face model [26] to the point cloud data captured for the neutral
/// pose"): rigid alignment from 3D landmarks (2D landmarks of the frontal RGB
/// lifted by the fused depth), a linear model fit (identity modes for the neutral,
/// the template's expression deltas for an expression; alternating closest points
/// on the scan and a regularized point-to-plane + landmark least-squares solve that
/// also updates the rigid pose), and a non-rigid refinement along the vertex
/// normals whose offsets are smoothed over the mesh (normalized Laplacian
/// diffusion), so vertices the scan does not see follow their neighbours.
///
/// Frames: the scan is in its frontal camera's frame (metres); template shapes are
/// in template units and frame (y up, z out of the face); a fit's pose maps them:
/// x_camera = pose * (metresPerUnit * x_template), the tracker's convention.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "wrinkle/blendshape/scan_fusion.hpp"
#include "wrinkle/camera.hpp"
#include "wrinkle/face_mesh.hpp"
#include "wrinkle/geometry/closest_point.hpp"
#include "wrinkle/registration/nonrigid_registration.hpp"

namespace wrinkle {

/// A fused scan prepared for fitting: its mesh (metres), closest-point tree,
/// normals, boundary flags and the 3D landmarks lifted from its frontal 2D ones.
struct ScanTarget {
    FaceMesh mesh;                              ///< fusedScanMesh(), metres, camera frame
    std::shared_ptr<const MeshClosestPoint> closest;
    Eigen::MatrixX3d normals;                   ///< per scan vertex, facing the camera
    std::vector<bool> boundary;                 ///< per scan vertex: on the scan's border
    std::vector<Eigen::Vector3d> landmarks;     ///< 68 (or none), camera frame metres
    std::vector<bool> landmarkValid;            ///< per landmark: lifted onto the scan
    int validLandmarks() const;
};

/// Builds the target. Throws InvalidInputError when the scan is empty.
ScanTarget makeScanTarget(const FusedScan& scan);
/// Options of fitLinearModel(): the template model (base + modes) and its pose fitted to a scan.
struct ModelFitOptions {
    int iterations = 10;              ///< correspondence + solve rounds
    double maxDistanceMm = 12.0;      ///< closest-point gate of the last round (the first uses 3x)
    double maxNormalAngleDeg = 50.0;  ///< template vs scan normal gate
    double landmarkWeight = 0.5;      ///< landmark term weight relative to the (mean) data term
    double regularization = 1e-4;     ///< Tikhonov weight on the coefficients (mm^2 per unit coefficient^2)
    double minCoefficient = -1e9, maxCoefficient = 1e9;  ///< box on the coefficients (expressions: [0, 1.2])
    bool solvePose = true;            ///< also update the rigid pose
    int samples = 4000;               ///< template vertices used (evenly subsampled)
};
/// What fitLinearModel() returns: coefficients, pose, fitted vertices and residual (mm).
struct ModelFitResult {
    Eigen::VectorXd coefficients;     ///< one per basis shape
    Pose pose = Pose::Identity();     ///< x_camera = pose * (metresPerUnit * x_template)
    Eigen::MatrixX3d vertices;        ///< base + sum c_k basis_k, template units and frame
    double rmsMm = 0;                 ///< point-to-plane rms over the last round's correspondences
    int correspondences = 0;
    std::string report() const;
};

/// Fits base + sum_k c_k basis[k] (each #V x 3, template units) and the pose to
/// `target`, starting from `initial`. `landmarkVertices` (68 or empty) pair with
/// target.landmarks. `fitVertices` restricts the data term (empty = all).
ModelFitResult fitLinearModel(const Eigen::MatrixX3d& base, const std::vector<Eigen::MatrixX3d>& basis,
                              const Eigen::MatrixX3i& triangles, double metresPerUnit, const Pose& initial,
                              const ScanTarget& target, const std::vector<int>& landmarkVertices,
                              const ModelFitOptions& options = {}, const std::vector<int>& fitVertices = {});
/// Options of the normal refinement: vertices moved along their normals toward the scan, smoothed.
struct NormalRefineOptions {
    int rounds = 3;                   ///< closest-point + offset rounds
    double maxDistanceMm = 6.0;       ///< larger normal offsets are not trusted
    double maxTangentialMm = 3.0;     ///< the scan point must lie this close to the vertex normal line
    double maxNormalAngleDeg = 45.0;
    int smoothIterations = 12;        ///< Laplacian diffusion of the offsets (uniform weights, step 0.5)
    /// > -1: only vertices whose normal faces the scan's camera (at the origin) with
    /// cos(normal, view ray) >= minViewCos take an offset from the scan; the others only
    /// get the diffused offsets of their neighbours. Grazing and back-facing vertices
    /// (jaw sides, under the chin, the lips' and lids' inner rims) otherwise match the
    /// noisiest part of a depth scan, its silhouette. -1: no gate.
    double minViewCos = -1.0;
    /// Offsets reach at most this many diffusion-weight units away from the data: the
    /// applied offset is scaled by min(1, w / fadeWeight), w the diffused data weight.
    double fadeWeight = 0.5;
};

/// Moves template vertices (camera frame, metres) along their normals onto the
/// scan, with the offsets smoothed and extrapolated over the mesh. Returns the
/// new positions; `meanOffsetMm` gets the mean |offset| applied.
Eigen::MatrixX3d refineAlongNormals(const Eigen::MatrixX3d& cameraVertices, const Eigen::MatrixX3i& triangles,
                                    const ScanTarget& target, const NormalRefineOptions& options = {},
                                    double* meanOffsetMm = nullptr);

/// Rigid pose from template landmark vertices (template units) to the target's
/// lifted landmarks (Kabsch on the valid non-contour landmarks 17..67, scale from
/// units). Returns false when fewer than 4 are valid.
bool poseFromLandmarks(const Eigen::MatrixX3d& templateVertices, const std::vector<int>& landmarkVertices,
                       double metresPerUnit, const ScanTarget& target, Pose& pose);

/// A frontal guess without landmarks: the template (y up, z out) turned to face
/// the camera, its bounding-box centre behind the scan's centroid.
Pose frontalGuessPose(const Eigen::MatrixX3d& templateVertices, double metresPerUnit, const ScanTarget& target);

}  // namespace wrinkle
