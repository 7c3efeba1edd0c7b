/// \file facelab/skin_patch.hpp
/// A flat skin patch with known wrinkles: height field, its exact gradient and a
/// shaded 8-bit "photo" (Lambert + ambient under a given light), the synthesis
/// benchmark's test case (paper section 3.3; see FINDINGS.md for its use).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "wrinkle/facelab/wrinkle_field.hpp"

namespace wrinkle {
/// Options of makeSkinPatch(); lengths in mm, image sizes in px.
struct SkinPatchOptions {
    int size = 512;                        ///< square image side, pixels
    double mmPerPixel = 0.25;              ///< skin scale
    int wrinkles = 6;                      ///< number of furrows
    double minDepthMm = 0.1, maxDepthMm = 0.8;
    double minWidthMm = 0.5, maxWidthMm = 2.0;
    double sharpness = 1.6;                ///< cross-section exponent (see Wrinkle)
    double orientationDeg = 0.0;           ///< main furrow direction (0 = horizontal, like forehead lines)
    double orientationJitterDeg = 15.0;    ///< per-furrow random deviation; >= 90 = any direction
    double curvature = 0.3;                ///< bend of a furrow (0 = straight)
    double poreAmplitudeMm = 0.01;         ///< std of band-limited pore noise
    /// Direction toward the light in the image frame (x right, y down, z out of the
    /// skin toward the camera); default: from the top, 45 degrees above the skin.
    Eigen::Vector3d towardLight{0.0, -1.0, 1.0};
    double ambient = 0.35;                 ///< ambient share
    double diffuse = 0.65;                 ///< Lambert share (1 = facing light gives full tone)
    cv::Vec3d skinTone{0.55, 0.66, 0.86};  ///< BGR albedo in [0, 1]
    double exposure = 1.0;                 ///< multiplies the photo
    double photoNoiseSigma = 0.0;          ///< Gaussian noise, 8-bit levels
    std::uint64_t seed = 1;
};
/// A skin patch with exact ground truth: height, gradient, shaded photo, furrow mask and furrows.
struct SkinPatch {
    cv::Mat heightMm;    ///< CV_32F size x size, mm (furrows negative)
    cv::Mat gradient;    ///< CV_32FC2 (gx, gy): central differences of heightMm divided by
                         ///< 2 * mmPerPixel (one-sided at the border), mm per mm, y down
    cv::Mat photo;       ///< CV_8UC3 BGR shaded image, normal = normalize(-gx, -gy, 1)
    cv::Mat mask;        ///< CV_8U 255 on furrows (deeper than 10 % of their depth)
    std::vector<Wrinkle> wrinkles;
    double mmPerPixel = 0.25;
    std::string report() const;
};

/// Generates the patch. Throws InvalidInputError on size < 16, mmPerPixel <= 0,
/// inverted ranges or a light below the skin (z <= 0).
SkinPatch makeSkinPatch(const SkinPatchOptions& options = {});

/// The shaded photo of any height field (mm) with the same model as makeSkinPatch.
cv::Mat shadeHeightField(const cv::Mat& heightMm, double mmPerPixel, const SkinPatchOptions& options);

}  // namespace wrinkle
