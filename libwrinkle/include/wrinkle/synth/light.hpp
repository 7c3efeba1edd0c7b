/// \file synth/light.hpp
/// Light for synthesis (beyond the paper, issue 6): the match between the light
/// baked into an exemplar's texture gradients and the photo's light decides the
/// quality (FINDINGS: 60 deg costs 0.2-0.33 correlation). These functions estimate
/// the photo's light and build "relit" exemplars whose gradient channels come from
/// shading the exemplar's own height map under that light.
///
/// Frame: image axes x right, y down, z out of the skin toward the camera; a
/// height field h (mm) has the normal n = normalize(-dh/dx, -dh/dy, 1) (slopes in
/// mm per mm). Shading model: I = albedo * (ambient + (1 - ambient) * max(0, n . l)).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "wrinkle/synth/exemplar_set.hpp"

namespace wrinkle {

/// A directional light + ambient.
struct Light {
    Eigen::Vector3d direction{0.0, -0.7071067811865476, 0.7071067811865476};  ///< unit, toward the light
    double ambient = 0.35;  ///< ambient share of a surface facing the light, [0, 1)
};

/// Light from the azimuth in the image plane (deg, atan2(y, x) of the direction; -90 =
/// from the top of the image), the elevation above the skin (deg) and the ambient share.
Light lightFromAngles(double azimuthDeg, double elevationDeg, double ambient = 0.35);

/// What an estimate found, and how well the model fits.
struct LightEstimate {
    Light light;
    double residual = 0;   ///< normals: RMS luminance residual; gradients: normalized matching energy
    long long samples = 0; ///< pixels (normals) or windows (gradients) used
    std::string method;    ///< "normals" or "gradients"
    std::string report() const;
};

/// Shades a height image (mm) with the model above; CV_32F luminance (albedo 1).
cv::Mat shadeHeight(const cv::Mat& heightMm, double mmPerPixel, const Light& light);

/// A copy of `e` whose gx, gy are the Sobel gradient (synth/gradient.hpp scale) of
/// shadeHeight(e.h) under `light`; name gets the suffix "_relit", meta records the light.
Exemplar relightExemplar(const Exemplar& e, const Light& light);
/// relightExemplar for every exemplar; the result has no folder (k-NN tables are not cached).
ExemplarSet relightExemplarSet(const ExemplarSet& set, const Light& light);

/// Least-squares light from unit normals (CV_32FC3, e.g. a rendered face mesh aligned
/// with the photo; the light comes out in the normals' frame, so camera-frame normals
/// facing the camera (-z) give a camera-frame light with z < 0) and the photo (8-bit BGR
/// or CV_32F luminance): I = c0 + c . n over `mask` (CV_8U, may be empty), refit on pixels
/// facing the light. When that light lies more than 60 deg from the mean normal (behind
/// the surface or grazing it: shading that barely follows the normals), or fewer than half
/// the pixels face it, the clamped model c0 + c1 max(0, n . l), c0, c1 >= 0, is searched instead
/// over directions within 60 deg of the mean normal (method says so). Throws
/// InvalidInputError on size mismatch or fewer than 16 usable pixels.
LightEstimate estimateLightFromNormals(const cv::Mat& normals, const cv::Mat& image, const cv::Mat& mask = {});
/// Options of the light estimation (directional light + ambient fitted to a photo).
struct LightSearchOptions {
    double azimuthStepDeg = 30;                   ///< coarse azimuth grid step (all 360 deg), refined to 1/4 of it
    std::vector<double> elevationsDeg{35, 60};    ///< elevations tried
    double ambient = 0.35;                        ///< ambient share of the relit exemplars
    int maxSide = 160;                            ///< side of the full-resolution input crop that is searched
    bool rerender = true;                         ///< score = matching energy x residual of the voted height re-shaded
                                                  ///< under the candidate vs the input (false: matching energy alone)
    int threads = 2;
    unsigned seed = 1;
};

/// Light from the photo's gradients alone (no mesh): analysis by synthesis. For each
/// candidate light, relights exemplars (every other one when more than 3) and measures how well their
/// windows explain the input's (gradient-only nearest-neighbour energy, contrast
/// normalized; times the residual of the voted height re-shaded under the candidate,
/// see LightSearchOptions::rerender) on the crop of the input with the most masked gradient energy;
/// returns the best, refined around it in azimuth. Throws InvalidInputError on bad input.
LightEstimate estimateLightFromGradients(const cv::Mat& gradientXY, const cv::Mat& mask, const ExemplarSet& set,
                                         const LightSearchOptions& options = {});

}  // namespace wrinkle
