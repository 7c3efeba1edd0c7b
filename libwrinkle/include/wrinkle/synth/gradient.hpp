/// \file synth/gradient.hpp
/// The gradient images that synthesis matches (paper 3.3, G_f and G_e), shared by
/// exemplar extraction (3.1), detection (3.2) and synthesis so that all three
/// use one definition and one scale.
///
/// Scale: 3x3 Sobel divided by 8, i.e. a central-difference derivative per pixel.
/// For a colour image the luminance is Y = (0.114 B + 0.587 G + 0.299 R) / 255 in
/// [0, 1], so gradients are "luminance units per pixel" (|g| <= 1). For a height
/// image the result is millimetres per pixel. Borders are replicated (BORDER_REPLICATE).
#pragma once

#include <opencv2/core.hpp>

namespace wrinkle {

/// Sobel gradient of the luminance of `image` (8-bit, 16-bit or float; 1, 3 or 4
/// channels; the same luminance as detect/edge_points.hpp's luminance()): CV_32FC2
/// (gx, gy), same size, units luminance per pixel. Throws InvalidInputError when empty.
cv::Mat gradientFromImage(const cv::Mat& image);

/// Sobel gradient of a CV_32F height image in mm: CV_32FC2 (gx, gy), mm per pixel (InvalidInputError when empty).
cv::Mat gradientFromHeight(const cv::Mat& heightMm);

/// Sobel gradient (scale above) of a 1-channel plane of any depth into CV_32F gx, gy; InvalidInputError if
/// empty or multi-channel. gx and gy get new buffers: Mats that shared data with them (copies of an Exemplar) keep theirs.
void sobelGradient(const cv::Mat& plane, cv::Mat& gx, cv::Mat& gy);

}  // namespace wrinkle
