/// \file synth/operator_fit.hpp
/// A photo's gradient explained by a learned linear operator (beyond the paper,
/// issue 18). The texture route matches exemplar windows only; where the light is
/// unknown the photo's gradient G_f still follows from the height through the
/// shading, nearly linearly for shallow skin relief: G_f ~ K * H with K a pair of
/// small convolution kernels (second derivatives along the light, cavity darkening,
/// exposure and gamma all fold into them). Instead of estimating a light, K is fitted
/// by least squares to the synthesized H_s and G_f (the light estimated jointly with
/// H_s), and H_s is refined to follow the photo through it:
///
///     min_H  sum_mask || K * H - g ||^2  +  mu || H - H_s ||^2,
///
/// a linear problem solved by conjugate gradients (zero borders, exact adjoints);
/// K is refitted on the refined height and the solve repeated (`rounds`).
#pragma once

#include <opencv2/core.hpp>

namespace wrinkle {

struct OperatorFitOptions {
    int kernelSize = 5;          ///< side of the kernels (odd, 3..9)
    double ridge = 1e-3;         ///< Tikhonov weight of the kernel fit, relative to the mean diagonal
    double priorWeight = 0.02;   ///< mu relative to the operator's largest squared gain (dimensionless)
    int rounds = 2;              ///< fit K, solve H, repeated
    int cgIterations = 30;       ///< conjugate-gradient iterations per solve
    double cgTolerance = 1e-4;   ///< stop when the residual norm falls below this share of the first
    int sampleStride = 2;        ///< kernel fit on every n-th pixel in x and y
};

/// The pair of kernels: gx = Kx * H, gy = Ky * H (cv::filter2D correlation, zero border).
struct LinearGradientOperator {
    cv::Mat kx, ky;  ///< CV_32F, kernelSize^2
    void apply(const cv::Mat& heightMm, cv::Mat& gx, cv::Mat& gy) const;
};

struct OperatorFitResult {
    cv::Mat height;              ///< CV_32F, mm
    LinearGradientOperator op;   ///< the last fitted operator
    double explainedBefore = 0;  ///< 1 - |K * H_s - g|^2 / |g|^2 over the mask, with K fitted on H_s
    double explainedAfter = 0;   ///< the same for the refined height and the last K
};

/// Least-squares kernels mapping `heightMm` to (gx, gy) inside `mask` (CV_8U, empty = all).
LinearGradientOperator fitGradientOperator(const cv::Mat& heightMm, const cv::Mat& gx, const cv::Mat& gy,
                                           const cv::Mat& mask, const OperatorFitOptions& options = {});

/// Refines `heightMm` (the EM result) so that a fitted linear operator of it matches
/// gx, gy (CV_32F, same size) inside `mask`. InvalidInputError on type / size
/// mismatch or bad options.
OperatorFitResult fitHeightToOperator(const cv::Mat& heightMm, const cv::Mat& gx, const cv::Mat& gy, const cv::Mat& mask,
                                      const OperatorFitOptions& options = {});

}  // namespace wrinkle
