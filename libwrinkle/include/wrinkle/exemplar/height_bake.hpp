/// \file exemplar/height_bake.hpp
/// Baking wrinkle height into texture space (paper 3.1 step 2): for every texel
/// of a W x H grid over the detail mesh's UV layout, the signed distance from the
/// detail surface M_e to a smooth surface (the registered neutral) measured along
/// the smooth surface's normal at the closest point, in millimetres. Also the
/// per-texel pixel pitch (mm of skin per texel) that synthesis needs to match
/// scales.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>

#include "wrinkle/face_mesh.hpp"
#include "wrinkle/geometry/uv_raster.hpp"
#include "wrinkle/progress.hpp"

namespace wrinkle {
/// Options of bakeHeight(): UV grid size, units and the distance gate of the smooth-surface search.
struct HeightBakeOptions {
    int width = 2048, height = 2048;  ///< texel grid over the UV square
    double mmPerUnit = 1.0;           ///< millimetres per mesh unit (both meshes share units)
    double maxDistanceMm = 20.0;      ///< texels whose closest smooth point is farther are invalid (holes, mismatch)
    int threads = 0;                  ///< 0 = hardware concurrency
};

/// A baked height image H_e and what it was baked from.
struct HeightBakeResult {
    cv::Mat heightMm;   ///< CV_32F H x W, mm, positive = detail surface outside (along the normal); NaN = invalid
    cv::Mat mask;       ///< CV_8U H x W, 255 = valid texel
    UvRaster raster;    ///< the detail mesh's UV raster used for the bake
    double minMm = 0, maxMm = 0, rmsMm = 0;  ///< statistics over valid texels
    int validTexels = 0;
    std::string report() const;
};

/// Bakes H_e. `smooth` is any mesh in the same units (shared connectivity is
/// used as a search hint when the triangle counts agree). Throws
/// InvalidInputError when `detail` has no UVs, either mesh is invalid, or the
/// options are out of range.
HeightBakeResult bakeHeight(const FaceMesh& detail, const FaceMesh& smooth, const HeightBakeOptions& options = {},
                            const ProgressCallback& progress = {});

/// Pixel pitch of a UV raster: millimetres of surface per texel step along x
/// (`alongX`) and along y (`alongY`), from each triangle's UV-to-3D Jacobian.
struct TexelPitch {
    cv::Mat alongX, alongY;  ///< CV_32F H x W, mm per texel; NaN on invalid texels
    /// Median of sqrt(alongX * alongY) over valid texels inside `rect` (empty = all).
    double medianIsotropic(const cv::Rect& rect = cv::Rect()) const;
    /// Medians of alongX and alongY inside `rect` (empty = all).
    Eigen::Vector2d medianXY(const cv::Rect& rect = cv::Rect()) const;
};

/// Computes the pitch of `raster` for `mesh` (the mesh it was rasterized from).
TexelPitch texelPitch(const FaceMesh& mesh, const UvRaster& raster, double mmPerUnit);

}  // namespace wrinkle
