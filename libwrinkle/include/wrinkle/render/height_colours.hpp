/// \file render/height_colours.hpp
/// One colour map for height images in pictures for people (the comparison picture,
/// the wrinkle-synth preview's close-up): blue = furrow (below the skin), grey = 0,
/// red = ridge, linear in the height and saturating at +-range.
#pragma once

#include <opencv2/core.hpp>

namespace wrinkle {

/// CV_8UC3 BGR picture of a CV_32F height image in mm; non-finite values are drawn as
/// 0. Throws InvalidInputError on another type or a range that is not positive.
cv::Mat heightColours(const cv::Mat& heightMm, double rangeMm);

}  // namespace wrinkle
