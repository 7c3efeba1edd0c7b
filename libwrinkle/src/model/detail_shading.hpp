// The photo's shading for the face fit: a smoothed grey image, the skin the landmarks
// enclose, visible vertices and a low-order spherical-harmonics light (the fit's dense
// photometric term: Lambertian skin of one smooth albedo under a distant light).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "wrinkle/camera.hpp"

namespace wrinkle::detail {

/// A grey image (CV_32F in [0, 1], smoothed) with its gradient, sampled bilinearly.
class ShadingImage {
public:
    /// `image`: CV_8UC3 BGR or CV_8UC1; `smoothPx`: Gaussian sigma; `roi`: the part kept (the
    /// face; empty = all); `channel`: of a BGR image, the channel read (0..2; -1 = the grey of
    /// all three). Throws InvalidInputError on another type or channel.
    ShadingImage(const cv::Mat& image, double smoothPx, const cv::Rect& roi = {}, int channel = -1);
    /// Intensity and gradient at the photo's pixel (x, y); false outside the kept part.
    bool sample(double x, double y, double& value, Eigen::Vector2d& gradient) const;

private:
    cv::Mat grey_, gx_, gy_;
    cv::Point origin_;
};

/// The skin the 68 landmarks enclose (jaw line up to above the brows), without the
/// eyes, brows, nostrils and lips (their albedo differs): CV_8U 255 = skin.
/// `neck` > 0: the neck under the jaw too (jaw landmarks 4-12 and the same line lowered by
/// this share of the face width).
cv::Mat skinMask(const std::vector<cv::Point2f>& landmarks, cv::Size size, double neck = 0);

/// Which vertices (camera frame, metres) are the nearest surface along their pixel's ray:
/// a z-buffer of the triangles at `scale` of the image's resolution, with a tolerance.
std::vector<bool> visibleVertices(const Eigen::MatrixX3d& cameraVertices, const Eigen::MatrixX3i& triangles,
                                  const Intrinsics& k, double scale = 0.5, double toleranceM = 0.004);

/// The 9 real spherical harmonics of order <= 2 (unnormalized) at unit normal n, and their
/// derivatives (9 x 3) when `d` is given.
Eigen::Matrix<double, 9, 1> shBasis(const Eigen::Vector3d& n, Eigen::Matrix<double, 9, 3>* d = nullptr);

/// Least-squares light (9 coefficients, albedo folded in) from intensities and camera-frame
/// normals, Huber-reweighted (8 rounds); `scale` returns the residuals' robust std.
Eigen::Matrix<double, 9, 1> fitLight(const std::vector<double>& intensity, const std::vector<Eigen::Vector3d>& normals,
                                     double& scale);

}  // namespace wrinkle::detail
