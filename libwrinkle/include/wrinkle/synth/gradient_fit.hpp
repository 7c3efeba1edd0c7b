/// \file synth/gradient_fit.hpp
/// Gradient fidelity after EM (beyond the paper, section 3.3). The EM of Eq. 1
/// only copies and averages exemplar height windows, so H_s is flatter than the
/// truth (FINDINGS: 0.75-0.95 of its spread) and its fine placement follows the
/// matched windows rather than the photo. Where the operator that turns a height
/// into the input's gradient is known, H_s is refined by Gauss-Newton on
///
///     E(H) = sum_mask || G(H) - g ||^2  +  mu * sum || H - H_s ||^2
///
/// with G(H) = Sobel(shadeHeight(H, pitch, light)) for relit exemplars (the
/// same operator that made their gradient channels) and G(H) = Sobel(H) for
/// height-gradient inputs. Each Gauss-Newton step is solved matrix-free by
/// conjugate gradients on 3x3 stencils (zero borders, exact adjoints).
/// The photo encodes the slope along the light's azimuth only; the prior term
/// keeps H_s where the data says nothing (slopes across the light, low
/// frequencies, which Sobel of shading annihilates).
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "wrinkle/synth/light.hpp"

namespace wrinkle {

struct GradientFitOptions {
    /// mu relative to the operator's squared gain (dimensionless): larger keeps
    /// more of H_s, smaller follows the gradients more. Chosen by synth_bench.
    double priorWeight = 0.005;
    int gaussNewtonSteps = 2;   ///< outer linearizations (1 is exact for the linear Sobel model)
    int cgIterations = 20;      ///< conjugate-gradient iterations per step (30: the same to 1e-4 in synth_bench
                                ///< and on an exemplar's own relit gradient, 1.4x the time; 15: 0.9899 there)
    double cgTolerance = 1e-4;  ///< stop when the residual norm falls below this share of the first
};

struct GradientFitResult {
    cv::Mat height;             ///< CV_32F, mm
    double dataBefore = 0;      ///< mean squared gradient residual over the mask, before
    double dataAfter = 0;       ///< ... and after the fit
    int cgIterationsRun = 0;    ///< summed over the Gauss-Newton steps
};

/// Reusable planes of fitHeightToGradient. Repeated fits of one size that pass the
/// same workspace allocate nothing but the result: fresh multi-MB planes are page
/// faults, measured at a third of a 512x512 fit on the 2-core VMs. Not thread-safe:
/// one workspace per thread.
struct GradientFitWorkspace {
    std::vector<cv::Mat> planes;
};

/// Refines `heightMm` (CV_32F, mm; the EM result) so that its gradient model
/// matches `gx`, `gy` (CV_32F, same size, synth/gradient.hpp scale) inside `mask`
/// (CV_8U, nonzero = data; empty = everywhere). `light` = nullptr: the Sobel model
/// (gx, gy in mm per pixel); otherwise shadeHeight under *light at `mmPerPixel`
/// (gx, gy in luminance per pixel). Throws InvalidInputError on type or size
/// mismatch, a non-positive pitch or bad options.
GradientFitResult fitHeightToGradient(const cv::Mat& heightMm, const cv::Mat& gx, const cv::Mat& gy, const cv::Mat& mask,
                                      double mmPerPixel, const Light* light, const GradientFitOptions& options = {});
/// The same, with the planes taken from (and left in) `workspace`.
GradientFitResult fitHeightToGradient(const cv::Mat& heightMm, const cv::Mat& gx, const cv::Mat& gy, const cv::Mat& mask,
                                      double mmPerPixel, const Light* light, const GradientFitOptions& options,
                                      GradientFitWorkspace& workspace);

}  // namespace wrinkle
