/// \file facelab/skin_scan.hpp
/// A built-in "wrinkled scan" for exemplar extraction (paper 3.1) without real
/// data: a skin patch (facelab/skin_patch.hpp) turned into the detailed mesh M_e
/// (a gently curved sheet, one vertex per patch pixel, displaced along its normal by
/// the patch height) with the patch photo as its texture T_e, plus the same sheet
/// without the wrinkles (the smooth face, for the "given smooth" route and scoring).
#pragma once

#include <opencv2/core.hpp>

#include "wrinkle/face_mesh.hpp"
#include "wrinkle/facelab/skin_patch.hpp"

namespace wrinkle {

/// Options of makeSkinScan().
struct SkinScanOptions {
    double bendRadiusMm = 120.0;  ///< the sheet curves about the vertical axis with this radius (<= 0: flat)
};

/// A wrinkled scan (M_e + T_e) with its smooth sheet and true height.
struct SkinScan {
    FaceMesh detail;    ///< M_e: wrinkled sheet, mm, UVs (texel centres of the patch images = vertices), normals
    FaceMesh smooth;    ///< the same sheet without wrinkles (same topology and UVs)
    cv::Mat texture;    ///< T_e: the patch photo (CV_8UC3 BGR) in the sheet's UV layout (row 0 = v 1)
    cv::Mat heightMm;   ///< the true height (patch.heightMm) in the same layout
    double mmPerPixel = 0.25;
};

/// Builds the scan of `patch` (size x size vertices, 2 (size-1)^2 triangles; vertex
/// (x, y) sits at the centre of patch pixel (x, y)). Throws InvalidInputError on an
/// empty patch.
SkinScan makeSkinScan(const SkinPatch& patch, const SkinScanOptions& options = {});

}  // namespace wrinkle
