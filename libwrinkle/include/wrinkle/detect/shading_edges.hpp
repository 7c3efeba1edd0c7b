/// \file detect/shading_edges.hpp
/// Lines that the face's own shape makes (beyond the paper): the paper's edge rule marks
/// every trough or crest of the luminance, and beside the nose, the lips and on the
/// forehead's turning sides the unwrinkled face's shading has troughs of its own (the
/// nose's side under a side light, the alar groove). Given the luminance the wrinkle-free
/// face predicts (e.g. the mesh's Lambertian shading under the photo's estimated light), a
/// line's share says how much of its trough or crest that prediction already has.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "wrinkle/detect/lines.hpp"

namespace wrinkle {

/// Per line of `lines`: the share of its luminance trough or crest that `shading` explains.
/// At each of the line's pixels the Hessian of log(luminance of `image`) (both Gaussian-smoothed
/// with sigma `sigmaPx` first) gives the curvature across the line, c_L (its eigenvalue of the
/// larger magnitude, along the eigenvector v), and the same second derivative of log(`shading`)
/// along v, c_S; the share is sum c_L c_S / sum c_L^2 over the pixels (1: the shading has the
/// whole trough, 0: none of it, < 0: the opposite). `image`: CV_8U/16U/32F, 1/3/4 channels;
/// `shading`: CV_32F of its size, > 0 where known (pixels where it is not, or the image is
/// dark, count for nothing; a line with none of its pixels known gets 0). Throws
/// InvalidInputError on a size or type mismatch or sigmaPx <= 0.
std::vector<double> lineShadingShares(const cv::Mat& image, const cv::Mat& shading, const std::vector<EdgeLine>& lines,
                                      double sigmaPx = 2.0);

}  // namespace wrinkle
