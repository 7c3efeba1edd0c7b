/// \file synth/specular.hpp
/// Highlights out of a skin photo (beyond the paper): the light estimate, the exemplar match
/// and the height-from-shading steps assume Lambertian skin, and a photo's specular highlights
/// (oily forehead and nose, the lit wall of a furrow) break all three (depth_scale_bench
/// --photo-look: Blinn-Phong highlights alone take the synthesized height's correlation with
/// the truth from 0.68 to 0.41, 2 cases; this removal: 0.373 -> 0.568 over 4 cases, the
/// Lambertian renders 0.757 -> 0.780, wrinkle_synth_bench 0.838 -> 0.841). Dichromatic model per pixel, in linear RGB:
/// I = d A + s W, A the skin's colour (the per-channel median over the mask), W white (the
/// light's colour); d, s >= 0 by least squares, the image without s W returned.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace wrinkle {

/// Options of removeSpecular().
struct SpecularOptions {
    double gamma = 2.2;       ///< the photo's encoding: linear = (value / 255)^gamma (sRGB-like; 1 = linear)
    double smoothPx = 1.0;    ///< the specular share is Gaussian-smoothed (sigma, px; 0 = off) before it is taken out
    /// > 0: the skin colour A is local: a Gaussian (sigma, px) over the mask of the first pass's diffuse
    /// colour (the photo minus s W with the global A), and s is solved again with it. Opt-in:
    /// depth_scale_bench 8 --photo-look (DS_ONLY_LOOK=1 DS_ONLY_SCALE=1) correlation 0.629 -> 0.673 at 15
    /// (every case up; 4 cases 0.651 -> 0.676, 8 px 0.683, 25 px 0.681, 40 px 0.665; Lambertian rows
    /// 0.787 -> 0.786), but wrinkle_synth_bench 5 --default-only mesh correlation 0.861 -> 0.847 (0.847-0.849
    /// at 8-40 px). Blurring the photo's own colour instead: 0.623. 0 = one skin colour (default). The
    /// pipeline's depth stage has its own removal with 15 (WrinkleSynthOptions::depthSkinColourPx).
    double localSkinPx = 0.0;
};

/// What removeSpecular() found.
struct DiffuseImage {
    cv::Mat bgr;              ///< CV_8UC3, the photo without its highlights (pixels off the mask as given)
    cv::Mat specular;         ///< CV_32F, s per pixel (linear, 0..~1; 0 off the mask)
    double skin[3] = {0, 0, 0};  ///< A: the skin's linear colour, BGR, unit length
    double meanSpecular = 0;  ///< mean s over the mask
    std::string report() const;
};

/// The photo (CV_8UC3 BGR) without its specular highlights over `mask` (CV_8U, same size;
/// empty = all). Throws InvalidInputError on a wrong type or size, or fewer than 16 mask pixels.
DiffuseImage removeSpecular(const cv::Mat& bgr, const cv::Mat& mask, const SpecularOptions& options = {});

}  // namespace wrinkle
