/// \file capture/depth_points.hpp
/// Depth image -> point cloud with normals from the image neighbours, a
/// validity-aware depth pyramid, and the unorganized cloud type used by scan
/// fusion and rig building (paper section 4: "merged into one smooth point cloud").
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "wrinkle/camera.hpp"

namespace wrinkle {

/// Options of depthToPoints and depthNormal.
struct DepthToPointsOptions {
    double minDepth = 0.1;       ///< m; nearer samples are invalid
    double maxDepth = 5.0;       ///< m; farther samples are invalid
    double maxDepthJump = 0.02;  ///< m; a neighbour further than this in depth is a silhouette, not surface
    int stride = 1;              ///< take every stride-th pixel in x and y (1 = all)
    cv::Rect roi;                ///< pixels to use; empty = the whole image
};

/// An unorganized cloud: N points and unit normals (normals face the camera).
struct PointCloud {
    Eigen::MatrixX3d points;   ///< N x 3, metres, camera frame of the source depth image
    Eigen::MatrixX3d normals;  ///< N x 3 unit normals, or 0 x 3 when unknown
    Eigen::MatrixX2i pixels;   ///< N x 2 (u, v) source pixel of each point, or 0 x 2
    int size() const { return static_cast<int>(points.rows()); }
};

/// The normal at pixel (u, v) of `depth` (CV_32F metres) from central differences
/// of the back-projected neighbours (one-sided at holes and silhouettes), oriented
/// toward the camera. Returns false when the pixel or both neighbours on an axis
/// are invalid.
bool depthNormal(const cv::Mat& depth, const Intrinsics& k, int u, int v, Eigen::Vector3f& normal,
                 float maxDepthJump = 0.02f);

/// All valid pixels of `depth` (CV_32F metres, 0 = invalid) as points with normals;
/// pixels without a normal are dropped. Throws InvalidInputError when depth is not
/// CV_32FC1 or its size differs from the intrinsics.
PointCloud depthToPoints(const cv::Mat& depth, const Intrinsics& k, const DepthToPointsOptions& options = {});

/// Half-resolution depth: each output pixel averages the valid inputs of its 2x2
/// block that lie within maxDepthJump of their nearest member (0 when none).
/// Use with Intrinsics::scaled(0.5).
cv::Mat downsampleDepth(const cv::Mat& depth, float maxDepthJump = 0.02f);

/// Transforms points and normals: p' = T p, n' = R n.
PointCloud transformed(const PointCloud& cloud, const Pose& pose);

}  // namespace wrinkle
