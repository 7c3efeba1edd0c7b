/// \file synth/line_directions.hpp
/// Where a photo's furrows run (beyond the paper): the local line direction of an image by
/// its structure tensor, and a smoothing along it. A furrow's shading changes slowly along
/// the furrow and fast across it, while sensor noise, stubble and albedo spots change both
/// ways: smoothing along the line keeps the furrow's profile and takes out what does not
/// follow it (the synthesis input, WrinkleSynthOptions::photoAlongMm), and a penalty on the
/// height's change along it keeps a fitted furrow a line (ShadingFitOptions::alongWeight).
#pragma once

#include <opencv2/core.hpp>

namespace wrinkle {

/// Per pixel of `image` (CV_32F, one channel): the unit tangent of the local line and its
/// coherence, as CV_32FC3 (tx, ty, coherence). The tangent is the eigenvector of the smaller
/// eigenvalue of the structure tensor (the outer product of the Sobel gradient, taken after a
/// Gaussian of sigma `gradientPx` (< 0.3: none), Gaussian-weighted with sigma `integratePx`);
/// the coherence ((l1 - l2) / (l1 + l2))^2 is 1 for one direction (a line or an edge), 0 for
/// none (flat or isotropic texture). Flat pixels get (1, 0, 0). Throws InvalidInputError for
/// an empty image, another type or integratePx <= 0.
cv::Mat lineDirections(const cv::Mat& image, double gradientPx, double integratePx);

/// `image` (CV_8U or CV_32F, 1 or 3 channels) smoothed along the line directions of
/// `directions` (lineDirections() of the image's size): per pixel a 1-D Gaussian of sigma
/// `sigmaPx` along the tangent (bilinear samples out to 2.5 sigma, every max(1, 2.5 sigma / 8) px), mixed with the pixel by
/// the coherence (flat or isotropic pixels stay as they are). Same size and type as `image`.
/// sigmaPx < 0.3 returns a copy. Throws InvalidInputError on a type or size mismatch.
cv::Mat smoothAlongLines(const cv::Mat& image, const cv::Mat& directions, double sigmaPx);

}  // namespace wrinkle
