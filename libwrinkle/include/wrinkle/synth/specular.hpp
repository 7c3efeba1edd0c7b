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
    /// > 0: the skin colour A is local: a Gaussian (sigma, px) over the mask of the photo's linear colour,
    /// each pixel weighed down by the highlight a first pass with the global A finds there; s is then
    /// solved again with it. Albedo blotches and a coloured fill light change the skin's chroma over a
    /// face, which a global A reads as highlight. 0 = global A (as before).
    double localSkinPx = 15.0;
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
