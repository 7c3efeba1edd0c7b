/// \file registration/rigid_icp.hpp
/// Fast projective point-to-plane ICP (Rusinkiewicz & Levoy 2001) of a point set
/// against a depth image, coarse to fine, warm-started from a given pose (paper
/// 4 and 4.1: scan registration and rigid head tracking).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "wrinkle/camera.hpp"

namespace wrinkle {

/// The target: a depth image and its half-resolution pyramid (level 0 = full).
class DepthPyramid {
public:
    DepthPyramid() = default;
    /// `depth` CV_32F metres (0 = invalid) of size k.width x k.height; shared, not copied.
    /// Throws InvalidInputError on a size/type mismatch or levels < 1.
    DepthPyramid(const cv::Mat& depth, const Intrinsics& k, int levels = 3, float maxDepthJump = 0.02f);
    int levels() const { return static_cast<int>(depth_.size()); }
    const cv::Mat& depth(int level) const { return depth_[level]; }
    const Intrinsics& intrinsics(int level) const { return k_[level]; }
    float maxDepthJump() const { return jump_; }

private:
    std::vector<cv::Mat> depth_;
    std::vector<Intrinsics> k_;
    float jump_ = 0.02f;
};

/// Options of projectiveIcp. Distances in metres.
struct ProjectiveIcpOptions {
    int levels = 3;                          ///< pyramid levels used (coarse to fine), <= the pyramid's
    std::vector<int> iterations = {4, 5, 8}; ///< per level, finest first (level 0, 1, 2, ...); missing = last value
    double maxDistance = 0.02;               ///< m; point-to-point gate at the finest level (x 2 per coarser level)
    double maxNormalAngleDeg = 60.0;         ///< source vs target normal gate (when source normals are given)
    double outlierSigmas = 3.0;              ///< reject |residual| > this x 1.4826 MAD (0 = off)
    double minOutlierThreshold = 0.001;      ///< m; the MAD gate never goes below this
    int minCorrespondences = 30;             ///< fewer = not converged
    double convergeTranslation = 2e-5;       ///< m; update below this and ...
    double convergeRotationDeg = 2e-3;       ///< ... below this stops a level
    double regularization = 1e-9;            ///< added to the 6x6 normal equations' diagonal
};

/// Result of projectiveIcp.
struct ProjectiveIcpResult {
    Pose pose = Pose::Identity();  ///< source -> camera of the depth image
    int iterations = 0;            ///< over all levels
    double rmse = 0.0;             ///< m, point-to-plane, inliers, at the finest level's last iteration
    int correspondences = 0;       ///< inliers at the last iteration
    bool converged = false;        ///< the finest level met the convergence test with enough correspondences
    double seconds = 0.0;
    std::string report() const;
};

/// Registers `source` (N x 3 points, metres, in their own frame; optional N x 3 unit
/// normals, empty to skip the normal gate) to `target`, starting from `initial`.
/// Each iteration projects every transformed point into the depth image, takes
/// that pixel's point and normal, gates by distance, normal angle and a robust
/// MAD rule, and solves the linearized point-to-plane problem.
ProjectiveIcpResult projectiveIcp(const Eigen::MatrixX3d& source, const Eigen::MatrixX3d& sourceNormals,
                                  const DepthPyramid& target, const Pose& initial,
                                  const ProjectiveIcpOptions& options = {});

/// Same with float points (the tracker's per-frame form; no copies).
ProjectiveIcpResult projectiveIcp(const std::vector<Eigen::Vector3f>& source,
                                  const std::vector<Eigen::Vector3f>& sourceNormals, const DepthPyramid& target,
                                  const Pose& initial, const ProjectiveIcpOptions& options = {});

/// Rotation angle of a pose in degrees (for error reports).
double rotationAngleDeg(const Pose& pose);

}  // namespace wrinkle
