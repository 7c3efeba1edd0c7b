/// \file facelab/wrinkle_field.hpp
/// Ground-truth wrinkles: height images in a mesh's UV space (mm, furrows are
/// negative) with forehead lines, crow's feet, frown lines and nasolabial folds
/// placed from the rig's 68 landmarks, plus fine pore noise. Every furrow is a
/// recorded polyline with depth, width and box, so detection and synthesis can be
/// scored against the exact answer. Works for any rig with UVs and landmarks
/// (built-in face, ICT); the UV-to-mm scale is measured on the mesh around the face.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "wrinkle/face_mesh.hpp"

namespace wrinkle {

enum class WrinkleFamily { Forehead, CrowsFeet, Frown, Nasolabial, Patch };
/// "forehead", "crowsFeet", "frown", "nasolabial", "patch".
std::string toString(WrinkleFamily family);

/// One furrow. Cross-section at distance d (mm) from the centre line:
/// h(d) = -depthMm * exp(-0.5 * |d / sigma|^sharpness), sigma chosen so that widthMm
/// is the full width at half depth; the depth tapers smoothly to 0 over the first
/// and last 20 % of the length.
struct Wrinkle {
    WrinkleFamily family = WrinkleFamily::Patch;
    std::vector<Eigen::Vector2d> polyline;  ///< centre line in image pixels (x right, y down)
    double depthMm = 0.3;                   ///< 0.1 .. 1 mm
    double widthMm = 1.0;                   ///< 0.5 .. 2 mm
    double lengthMm = 0.0;                  ///< arc length
    cv::Rect box;                           ///< pixels where |h| > 1 % of depth
};
/// Options of generateWrinkleField(); depths and widths in mm, image size in px.
struct WrinkleFieldOptions {
    int size = 1024;                    ///< height image is size x size over the UV square
    double minDepthMm = 0.1, maxDepthMm = 1.0;
    double minWidthMm = 0.6, maxWidthMm = 2.0;
    double sharpness = 1.6;             ///< cross-section exponent (2 = Gaussian, < 2 = sharper V)
    int foreheadLines = 4;              ///< horizontal lines above the brows
    int crowsFeetPerEye = 3;            ///< fan at each outer eye corner
    int frownLines = 2;                 ///< vertical lines between the brows
    bool nasolabial = true;             ///< one fold per side, nose wing to below the mouth corner
    double poreAmplitudeMm = 0.015;     ///< std of band-limited pore noise (0 = none)
    std::uint64_t seed = 1;
};
/// One wrinkle family's region in the height image.
struct WrinkleRegion {
    WrinkleFamily family;
    cv::Rect box;                       ///< union of its wrinkles' boxes, pixels
};
/// Ground-truth wrinkles of a mesh: UV height images (total and per family) and every furrow.
struct WrinkleField {
    cv::Mat heightMm;                   ///< CV_32F, size x size, row 0 = v 1; wrinkles + pores
    std::vector<cv::Mat> familyHeightMm;///< 4 CV_32F layers (Forehead, CrowsFeet, Frown, Nasolabial); sum + pores = heightMm
    cv::Mat poresMm;                    ///< CV_32F pore noise layer
    cv::Mat mask;                       ///< CV_8U 255 where a furrow is deeper than 10 % of its depth
    std::vector<Wrinkle> wrinkles;
    std::vector<WrinkleRegion> regions;
    double mmPerPixelU = 0.0, mmPerPixelV = 0.0;  ///< measured skin scale of the image
    std::string report() const;
};

/// Generates wrinkles for `mesh` (needs UVs) using `landmarks` (68 iBUG vertex
/// indices). Throws InvalidInputError without UVs, with fewer than 68 landmarks or
/// a degenerate UV layout around the face.
WrinkleField generateWrinkleField(const FaceMesh& mesh, const std::vector<int>& landmarks,
                                  const WrinkleFieldOptions& options = {});

/// Per-family amplitude in [0, 1] for expression weights (names from a rig): e.g.
/// forehead lines follow browRaiser/browInnerUp, frown lines browLower/browDown,
/// crow's feet and nasolabial folds smile/grin/cheekSquint. Order: Forehead,
/// CrowsFeet, Frown, Nasolabial. `restAmplitude` is the neutral face's share.
Eigen::Vector4d wrinkleActivation(const std::vector<std::string>& names, const Eigen::VectorXd& weights,
                                  double restAmplitude = 0.25);

/// The height image with each family scaled by `activation` (pores unscaled).
cv::Mat composeWrinkleHeight(const WrinkleField& field, const Eigen::Vector4d& activation);

/// JSON record: wrinkles (family, polyline, depth, width, length, box), regions, scale.
nlohmann::json toJson(const WrinkleField& field);

}  // namespace wrinkle
