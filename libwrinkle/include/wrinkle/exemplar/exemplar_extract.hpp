/// \file exemplar/exemplar_extract.hpp
/// Exemplar extraction (paper 3.1): from one detailed face scan M_e with its
/// texture T_e to an exemplar set of (G_e, H_e) pairs: H_e = signed height of
/// M_e over a smooth face along its normal, baked into UV space in mm; G_e =
/// Sobel of T_e's luminance in the same UV space; cropped (forehead by default)
/// and rotated (0, 30, ..., 150 degrees) with the gradient vectors turned too.
///
/// Where the smooth face comes from (first that applies):
///  1. `displacement` given: the scan is base mesh + displacement map; H_e is the
///     high-passed map times its scale (DisplacementMapOptions); `detail` is the base.
///  2. `smooth` given: used as is (same units; shared connectivity speeds the search).
///  3. `neutral` given: registered onto `detail` by cluster-rigid non-rigid
///     registration (registration/nonrigid_registration.hpp), as in the paper.
///  4. none: `detail` smoothed by uniform Laplacian smoothing at a Gaussian-like
///     scale of `smoothScaleMm` (iterations = (scale / mean edge length)^2 / step).
#pragma once

#include <opencv2/core.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "wrinkle/exemplar/displacement_map.hpp"
#include "wrinkle/exemplar/exemplar_crop.hpp"
#include "wrinkle/face_mesh.hpp"
#include "wrinkle/progress.hpp"
#include "wrinkle/registration/nonrigid_registration.hpp"
#include "wrinkle/synth/exemplar_set.hpp"

namespace wrinkle {

/// A named crop rectangle: pixels of the bake grid (x, y, w, h; x right, y down),
/// or UV when inUv (x = u_min, y = v_min, width = du, height = dv; v up).
struct ExemplarCrop {
    std::string name = "crop";
    cv::Rect2d rect;
    bool inUv = false;
};

/// The inputs. Meshes share units; the texture and displacement map use detail's UVs.
struct ExemplarSource {
    FaceMesh detail;               ///< M_e with UVs (or the base mesh with a displacement map)
    cv::Mat texture;               ///< T_e, 8-bit colour (BGR) in detail's UV layout
    FaceMesh smooth;               ///< optional smooth face (route 2)
    FaceMesh neutral;              ///< optional smooth neutral to register (route 3)
    cv::Mat displacement;          ///< optional displacement map (route 1)
    cv::Mat normalMap;             ///< optional tangent-space normal map of the same detail: when the displacement
                                   ///< scale is not set (<= 0), it is fitted from this (estimateDisplacementScale)
    std::vector<int> landmarks;    ///< optional 68 iBUG landmark vertices of detail (default forehead crop)
    nlohmann::json provenance = nlohmann::json::object();  ///< e.g. input file names; copied into the manifest
};
/// Options of extractExemplars() (paper 3.1); lengths in mm unless noted.
struct ExemplarExtractOptions {
    int resolution = 2048;          ///< UV bake grid is resolution x resolution texels
    double mmPerUnit = 0.0;         ///< mm per mesh unit; 0 = from detail.units (error when "unknown")
    std::vector<double> rotationsDeg{0, 30, 60, 90, 120, 150};  ///< paper 3.1: six exemplars
    std::vector<ExemplarCrop> crops;  ///< empty = one automatic forehead crop (landmarks, else wrinkle energy)
    double autoCropWidthMm = 60.0, autoCropHeightMm = 25.0;  ///< size of the automatic crop
    double targetMmPerPixel = 0.0;  ///< exemplar pitch; 0 = the crop's native pitch (anisotropy removed)
    double smoothScaleMm = 3.0;     ///< route 4: smoothing scale (wrinkles are narrower, faces broader)
    NonrigidRegistrationOptions registration;  ///< route 3
    DisplacementMapOptions displacement;       ///< route 1
    double lambdaHint = 10.0;       ///< paper's lambda, stored in the manifest
    int threads = 0;                ///< 0 = hardware concurrency
};

enum class SmoothRoute { DisplacementMap, Given, Registered, Laplacian };
std::string toString(SmoothRoute route);
/// What extractExemplars() returns: the exemplar set, the full UV planes and diagnostics.
struct ExemplarExtractResult {
    ExemplarSet set;                  ///< the exemplars (crop x rotation), ready to save
    ExemplarPlanes uv;                ///< full UV planes (h in mm, 0 where invalid; gx, gy; mask; texture)
    std::vector<cv::Mat> textures;    ///< per exemplar, the rotated texture crop (previews)
    std::vector<ExemplarCrop> cropsPx;  ///< the crops used, in pixels of the bake grid
    SmoothRoute route = SmoothRoute::Laplacian;
    NonrigidRegistrationResult registration;  ///< filled on route 3
    FaceMesh smoothUsed;              ///< the smooth surface heights were measured against (routes 2-4)
    double mmPerUnit = 1.0;
    double heightMinMm = 0, heightMaxMm = 0, heightRmsMm = 0;  ///< over valid UV texels
    DisplacementScaleFit scaleFit;    ///< filled when the displacement scale was fitted from the normal map
    double seconds = 0;
    std::string report() const;
};

/// Runs extraction. Throws InvalidInputError on unusable input (no UVs, empty
/// texture, unknown units without mmPerUnit, empty crop, bad options).
ExemplarExtractResult extractExemplars(const ExemplarSource& source, const ExemplarExtractOptions& options = {},
                                       const ProgressCallback& progress = {});

/// Preview for people: one row per exemplar, height colour map (blue = below
/// the smooth surface, red = above, grey = invalid, symmetric range printed)
/// beside the texture crop. CV_8UC3.
cv::Mat renderExemplarPreview(const ExemplarExtractResult& result, int tileHeight = 160);

/// Saves the set (ExemplarSet::save: EXRs + manifest.json), the full UV height
/// `uv_height.exr` (channels h, mask) and, when `preview`, `preview.png`
/// (renderExemplarPreview with `previewTileHeight`).
void saveExemplarOutput(ExemplarExtractResult& result, const std::string& folder, bool preview, int previewTileHeight = 160);

}  // namespace wrinkle
