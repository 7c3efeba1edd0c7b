/// \file exemplar/exemplar_crop.hpp
/// Cropping and rotating exemplar planes (paper 3.1: "we manually crop the
/// wrinkle region on the forehead ... compute new exemplars by rotation").
/// Rotation turns the gradient VECTORS with the image: if I'(q) = I(R^T q) then
/// grad I'(q) = R grad I(R^T q), so (gx, gy) are resampled and multiplied by R.
/// Optional resampling to an isotropic pixel pitch uses the same chain rule.
///
/// Angles are counter-clockwise as seen on screen (x right, y down): a feature to
/// the right of the centre moves above it at +90 degrees.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "wrinkle/face_mesh.hpp"
#include "wrinkle/synth/exemplar_set.hpp"

namespace wrinkle {

/// Co-registered planes in one image space (the full UV bake or a crop of it).
struct ExemplarPlanes {
    cv::Mat h;        ///< CV_32F height, mm (values on invalid texels are ignored)
    cv::Mat gx, gy;   ///< CV_32F gradient (Sobel/8 of luminance), per pixel
    cv::Mat mask;     ///< CV_8U, 255 = valid
    cv::Mat texture;  ///< optional CV_8UC3 colour in the same space (previews)
};
/// How cropAndRotate() rotates and resamples a crop.
struct CropTransform {
    double rotationDeg = 0.0;                 ///< counter-clockwise on screen
    Eigen::Vector2d sourcePitchMm{1.0, 1.0};  ///< mm per source pixel along x and y
    double targetMmPerPixel = 0.0;            ///< output pitch; 0 = sqrt(pitch_x * pitch_y)
    bool clipToRect = true;                   ///< source samples outside the crop rectangle are invalid
};

/// Crops `rectPx` (pixel rectangle of `src`, may be fractional) and rotates and
/// resamples it. The output canvas is the bounding box of the rotated rectangle;
/// texels whose source lies outside the rectangle (when clipToRect), outside the
/// image, or next to an invalid source texel are invalid (mask 0, h = 0).
/// Throws InvalidInputError when the planes are empty or of different sizes,
/// or the rectangle is empty.
ExemplarPlanes cropAndRotate(const ExemplarPlanes& src, const cv::Rect2d& rectPx, const CropTransform& transform);

/// Rotates a whole exemplar by `deg` (same pitch), gradients turned with it;
/// name gets the suffix "_rDDD", rotationDeg is accumulated.
Exemplar rotateExemplar(const Exemplar& exemplar, double deg);

/// The pixel rectangle of size sizePx (w, h) with the most line-like height
/// detail: score = local energy of the height gradient times the squared
/// coherence of its structure tensor (lines score high, isotropic pores and
/// stubble low), among rectangles whose texels are >= minValid valid.
/// Returns an empty rect when none qualifies.
cv::Rect2d findWrinkleCrop(const cv::Mat& heightMm, const cv::Mat& mask, const cv::Size& sizePx,
                           double minValid = 0.98);

/// Forehead rectangle above the brows from 68 iBUG landmark vertex indices
/// (brows 17..26) of `mesh`, in pixels of a W x H UV image: spanning the brows
/// horizontally and `heightMm` upward starting `gapMm` above the highest brow
/// point (assumes v up = face up in the UV layout). pitchYMm = mm per pixel
/// along y there. Throws InvalidInputError with fewer than 27 landmarks or no UVs.
cv::Rect2d foreheadCropFromLandmarks(const FaceMesh& mesh, const std::vector<int>& landmarks, int width, int height,
                                     double pitchYMm, double heightMm = 30.0, double gapMm = 8.0);

}  // namespace wrinkle
