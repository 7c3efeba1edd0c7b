/// \file geometry/uv_raster.hpp
/// Rasterization of a mesh's UV layout into a W x H texel grid: for every texel,
/// which triangle covers it and the barycentric weights there. This is how
/// per-surface quantities (heights, positions, normals) are baked into texture
/// space (paper 3.1: "store height values into a height image H_e ... using
/// texture coordinates of M_e").
///
/// Texel convention (same as the texture images): texel (x, y), x right, y down,
/// covers u in [x/W, (x+1)/W] and v in [1-(y+1)/H, 1-y/H]; its centre is sampled
/// at u = (x + 0.5)/W, v = 1 - (y + 0.5)/H (v up, row 0 at v = 1).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "wrinkle/face_mesh.hpp"

namespace wrinkle {

/// Which triangle covers each texel and where.
struct UvRaster {
    int width = 0, height = 0;
    cv::Mat triangle;  ///< CV_32S H x W: triangle index, -1 = texel outside every triangle (invalid)
    cv::Mat bary;      ///< CV_32FC3 H x W: barycentric weights of the triangle's corners (0,1,2)

    bool valid(int x, int y) const { return triangle.at<int>(y, x) >= 0; }
    /// CV_8U mask: 255 where a triangle covers the texel, 0 elsewhere.
    cv::Mat mask() const;
    /// Number of covered texels.
    int coveredTexels() const;

    /// Interpolates a per-vertex quantity (#V x 3, e.g. positions or normals)
    /// at texel (x, y) through the mesh's triangles; the texel must be valid.
    Eigen::Vector3d interpolate(const Eigen::MatrixX3i& triangles, const Eigen::MatrixX3d& perVertex, int x,
                                int y) const;
};

/// Options of rasterizeUv.
struct UvRasterOptions {
    /// A texel is covered when its centre lies inside a triangle or within
    /// `edgeTolerance` texels of it (closes cracks along shared edges; 0 = strict).
    double edgeTolerance = 1e-4;
    int threads = 0;  ///< 0 = hardware concurrency
};

/// Rasterizes `mesh`'s UV triangles at width x height. When UV islands overlap,
/// the triangle with the lower index wins (deterministic). Degenerate UV
/// triangles cover nothing. Throws InvalidInputError when the mesh has no UVs or
/// the size is not positive (at most kMaxImageSide, see io/image_io.hpp).
UvRaster rasterizeUv(const FaceMesh& mesh, int width, int height, const UvRasterOptions& options = {});

/// Texel centre (x, y) in UV coordinates (see the file comment).
inline Eigen::Vector2d texelToUv(double x, double y, int width, int height) {
    return {(x + 0.5) / width, 1.0 - (y + 0.5) / height};
}
/// UV coordinates to continuous texel coordinates (inverse of texelToUv).
inline Eigen::Vector2d uvToTexel(const Eigen::Vector2d& uv, int width, int height) {
    return {uv.x() * width - 0.5, (1.0 - uv.y()) * height - 0.5};
}

}  // namespace wrinkle
