/// \file pipeline/height_from_shading.hpp
/// Depth that follows the photo (beyond the paper): synthesis copies the exemplars'
/// heights, so a deep furrow in the photo comes out as deep as the exemplar's furrows
/// (the Lee Perry-Smith forehead: +-0.2 mm) and a faint one as deep too. The photo's
/// shading says how deep its furrows are: with the face mesh's normals and the
/// estimated light, a height h changes the Lambertian shading by
/// dI / I = (1 - a) (-grad_s h . l) / (a + (1 - a) max(n . l, 0)) (grad_s: the surface
/// gradient, from the mesh's depth under each pixel; to first order, ShadingScaleOptions::nonlinear
/// uses the full ratio). The scale of the synthesized height is the one whose band-passed
/// predicted contrast best fits the photo's band-passed relative contrast, per region.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "wrinkle/camera.hpp"
#include "wrinkle/synth/light.hpp"

namespace wrinkle {

/// How heightScaleFromShading() matches the predicted contrast to the photo's.
enum class ShadingContrast {
    Std,  ///< equal standard deviations (photo contrast the height does not explain inflates the scale)
    Fit,  ///< least squares of the prediction against the photo (a height unlike the photo's shrinks it)
};

/// Options of heightScaleFromShading().
struct ShadingScaleOptions {
    double highPassMm = 2.5;   ///< both contrasts are high-passed: minus a Gaussian blur of this sigma (mm of skin)
    /// ... and low-passed (Gaussian, sigma in mm; 0 = off): the band of a furrow's shading,
    /// without the pores and fine texture that the exemplars' heights and the photo add
    /// (depth_scale_bench, ICT face lab, furrows 0.3-1 mm, LPS exemplars, the first-order Std
    /// step without the shading fit: RMS ratio 0.73 at 0.6 mm, 0.86 at 1.0, 0.90 at 1.2, 0.94
    /// at 1.5; 0.59 without; nonlinear Fit with the shading fit, 4 cases: 0.80 at 0.6 mm,
    /// 0.83 at 1.2, 0.74 without).
    double lowPassMm = 1.2;
    /// true: the predicted shading is the full Lambertian ratio of the height-tilted normal
    /// (with a near-frontal light a furrow darkens both its walls, to second order in the
    /// gradient); false: its first order only, the dark/bright pair beside a furrow
    bool nonlinear = true;
    /// Fit: the true height comes out at scale 0.97 under the true light (depth_scale_bench 1
    /// DS_DEBUG=1; the first-order Std of before: 2.49)
    ShadingContrast contrast = ShadingContrast::Fit;
    /// true: the photo is divided by the mesh's unwrinkled shading a + (1 - a) max(n . l, 0.05)
    /// before its low-pass (the albedo), so that the ratio is the height's shading alone; false:
    /// the photo over its own low-pass, which keeps the face's curvature shading (depth_scale_bench
    /// experiment, case 0, true light: correlation with the exact shading ratio of the true height
    /// 0.963 vs 0.820 at 2.5 mm)
    bool meshShading = true;
    double minScale = 0.25;    ///< the scale is clamped to [minScale, min(maxScale, maxDepthMm / deepest)]
    double maxScale = 6.0;
    /// the upper bound is also the scale that makes the region's deepest synthesized point (max |h|
    /// over the mask) this deep, mm (0 = off): skin profilometry puts older adults' deep forehead,
    /// glabellar and nasolabial wrinkles at several tenths of a millimetre up to about a millimetre
    /// (depth_scale_bench 4 --photo-look, furrows 0.3-1 mm: Lambertian 0.97 / 0.780, photo-look
    /// 1.02 / 0.569 at 1.0; 0.99 / 0.780, 1.02 / 0.568 off; with maxScale 12 and 1.5 mm: photo-look
    /// 1.32 / 0.571, the forehead's fit runs to 12-15: maxScale stays. Off by default: at 1.0
    /// wrinkle_synth_bench 5 --default-only gives mesh correlation 0.836 against 0.841 off, and on
    /// the Biden portrait maxScale binds first; `wrinkle-synth run --max-depth MM`)
    double maxDepthMm = 0.0;
    int minPixels = 100;       ///< fewer usable pixels: no estimate (scale 1)
    /// predicted and photo contrast correlating less: no estimate (scale 1, or the shared scale
    /// below). At a correlation of 0.16 the least-squares scale is set by the contrast ratio alone
    /// and runs into maxScale (the Biden portrait); depth_scale_bench 4: 0.81 / 0.617 at 0.05,
    /// 0.81 / 0.618 at 0.3.
    double minCorrelation = 0.3;
    /// the pipeline's depth-scale stage: regions without an estimate take the median scale of the
    /// regions with one (the face's wrinkles share a depth; false: they keep 1, the exemplars'
    /// depth). Off: depth_scale_bench 4 RMS ratio 0.86 / corr 0.600 with it, 0.81 / 0.618 without
    /// (the regions without an estimate are mostly false detections, scaled up they add noise).
    bool shareScale = false;
};

/// One estimate.
struct ShadingScale {
    double scale = 1.0;        ///< multiply the synthesized height by this
    bool estimated = false;    ///< false: too few pixels or no correlation (scale 1, or shared)
    bool shared = false;       ///< not estimated here: the median scale of the regions estimated (ShadingScaleOptions::shareScale)
    /// estimated, but the best fit lay outside [minScale, maxScale] (searched up to 4x beyond them):
    /// `scale` is the bound, not a measurement; `unbounded` says where the fit wanted it
    bool bounded = false;
    double unbounded = 1.0;    ///< the fit's scale before the bounds (= scale when not bounded)
    double maxScale = 0;       ///< the upper bound used: min(maxScale, maxDepthMm / deepest) (0: no estimate)
    bool depthBound = false;   ///< that bound is maxDepthMm's (below ShadingScaleOptions::maxScale)
    double photoContrast = 0;  ///< std of the photo's band-passed relative contrast over the pixels
    double heightContrast = 0; ///< std of the contrast the synthesized height predicts (unscaled)
    double correlation = 0;    ///< Pearson correlation of the two (unscaled height)
    int pixels = 0;
    std::string report() const;
};

/// Scale of `heightMm` (CV_32F, mm, the photo's pixels) over `mask` (CV_8U) so that the
/// shading it predicts has the photo's contrast. `image`: the photo (8-bit BGR or
/// CV_32F luminance); `depthM` (CV_32F metres, 0 = off the mesh) and `normals`
/// (CV_32FC3, camera frame, facing the camera) of the face mesh rendered by the photo's
/// camera (intrinsics `k`); `light`: the photo's light in the camera frame;
/// `mmPerPixel`: the skin pitch. Throws InvalidInputError on size or type mismatches.
ShadingScale heightScaleFromShading(const cv::Mat& image, const cv::Mat& heightMm, const cv::Mat& mask,
                                    const cv::Mat& depthM, const cv::Mat& normals, const Intrinsics& k,
                                    const Light& light, double mmPerPixel, const ShadingScaleOptions& options = {});

/// Options of fitHeightToShading().
struct ShadingFitOptions {
    // defaults measured on depth_scale_bench 2 (ICT face lab, furrows 0.3-1 mm, LPS
    // exemplars; with DS_SFIT=1 and the DS_SFIT_* overrides)
    double highPassMm = 2.5;   ///< the photo over its Gaussian blur of this sigma (mm of skin): the shading ratio to explain
    double lowPassMm = 0.0;    ///< ... the photo Gaussian-blurred at this sigma first (mm; 0 = off)
    bool meshShading = true;   ///< the photo over the mesh's unwrinkled shading first (as ShadingScaleOptions::meshShading)
    double detailMm = 1.5;     ///< the synthesized height's band kept as is: minus its Gaussian blur of this sigma (mm)
    double detailGain = 1.0;   ///< ... times this (0: the shape is the fit's alone, the synthesized height only its prior)
    /// true: the shading residual is the one of the whole height h_c + (H - L(H)) (the kept
    /// fine band tilts the normal too); false: of the coarse height h_c alone
    bool shadeDetail = false;
    /// weight of the shading residual (ratio)^2 (depth_scale_bench 4 with meshShading, no clamp:
    /// RMS ratio 0.75 / corr 0.609 at 10, 0.81 / 0.617 at 30, 0.86 / 0.616 at 100; with
    /// clampRange 1.5: 0.80 / 0.618 at 30, 0.84 / 0.617 at 100)
    double shadingWeight = 100.0;
    double priorWeight = 0.05;     ///< weight of (h - coarse synthesized height)^2, per mm^2
    double smoothWeight = 0.1;     ///< weight of |grad h|^2 (mm per mm of skin)^2
    int gaussNewtonSteps = 4;      ///< the Lambertian shading is relinearized at the height of the last step
    /// the result is clamped to this multiple of the range of `heightMm` over the mask (its
    /// minimum and maximum, each widened to include 0; 0 = no clamp): on a real photo whose shading
    /// the Lambertian model explains poorly (albedo, stubble, an ambient-heavy light estimate) the
    /// fit otherwise invents ridges (the Biden portrait: +2.15 mm against +0.40 mm before the fit)
    double clampRange = 1.5;
    /// weight of (h_c + fine band)^2 where the height is above 0 at the linearization point, per
    /// mm^2 (0 = off): furrows are free, ridges cost. Without it the fit, started from the
    /// synthesized height, keeps a narrow synthesized furrow on the dark upper wall of a wide true
    /// furrow and makes a ridge of the bright lower wall (depth_scale_bench 4, RMS ratio / corr:
    /// 0.84 / 0.617 at 0, 0.92 / 0.733 at 1, 0.97 / 0.757 at 3, 1.01 / 0.764 at 10; solving at 1/4
    /// of the resolution first and starting from that: 0.85 / 0.617)
    double ridgeWeight = 3.0;
    /// the pipeline's depth-scale stage: the fit runs only on the regions whose scale was measured
    /// (ShadingScale::estimated and not bounded): where the shading model did not explain the photo's
    /// contrast within the bounds, refitting the coarse height to that model invents shape. Off:
    /// depth_scale_bench 4 --photo-look, Lambertian 0.96 / 0.772 on vs 0.99 / 0.780 off, photo-look
    /// 0.60 / 0.386 vs 1.02 / 0.568 (the bounded forehead gains most from the fit); on the Biden
    /// portrait (every region bounded or unestimated) it is --no-shading-fit: cleaner forehead lines
    bool measuredRegionsOnly = false;
    /// weight of the height's derivative along the photo's local line direction, times the
    /// direction's coherence ((mm per mm of skin)^2; 0 = off): a furrow's depth changes slowly
    /// along it, so the fit keeps a line a line instead of breaking it into blobs where the
    /// photo's shading is noisy or has albedo spots. The direction is the structure tensor's of
    /// the photo's shading ratio (gradients after a Gaussian of alongSigmaMm / 2, integrated over
    /// a Gaussian of alongSigmaMm). depth_scale_bench 4 --photo-look (photoSmoothMm 0.4, before
    /// photoAlongMm): photo-look correlation 0.613 at 0, 0.618 at 0.3, 0.621 at 1, 0.628 at 3, 0.637
    /// at 10, 0.648 at 30, 0.652 at 100, 0.645 at 300; Lambertian 0.788, 0.790, 0.792, 0.794, 0.794,
    /// 0.785, 0.762, 0.723 (the unit test's plane needs 100 for a visible effect)
    double alongWeight = 30.0;
    double alongSigmaMm = 1.5;
    /// with a `specular` map (the highlight share taken out of the photo, DiffuseImage::specular; the
    /// pipeline passes removeSpecular's): each pixel's shading weight is shadingWeight / (1 + (s /
    /// highlightSoftness)^2), so where a highlight was taken out (its diffuse estimate least sure) the
    /// prior and the line penalty lead (linear s per unit white; 0 = off). depth_scale_bench 8
    /// --photo-look (DS_ONLY_LOOK=1 DS_ONLY_SCALE=1): correlation 0.629 -> 0.651 at 0.15 (RMS ratio 0.98 ->
    /// 0.82); a lower shadingWeight alone (50, 25) does not do it (0.678 / 0.678 against 0.692, on top of
    /// SpecularOptions::localSkinPx 15); weights rescaled to keep their mean at shadingWeight: 0.648;
    /// wrinkle_synth_bench 5 --default-only unchanged (0.861)
    double highlightSoftness = 0.15;
};

/// Coarse shape from the photo's own shading, combined with the synthesized fine detail.
/// Over `mask`, solves (Gauss-Newton, sparse normal equations) for the coarse height h_c
/// (mm) minimizing
///   shadingWeight * sum (R(grad h_c) - q)^2 + priorWeight * sum (h_c - L(H))^2
///   + smoothWeight * sum |grad h_c|^2 * mmPerPixel^-2
///   + alongWeight * sum coherence (t . grad (h_c + H - L(H)))^2 * mmPerPixel^-2,
/// where q is the photo over its low-pass, R the Lambertian shading of the mesh normal
/// tilted by the surface gradient of h over the untilted shading (ambient and direction of
/// `light`), L a Gaussian blur of sigma detailMm, H = `heightMm`, t the photo's local line
/// direction (ShadingFitOptions::alongWeight); pixels next to the
/// mask hold L(H).
/// Returns h_c + (H - L(H)) inside the mask (clamped to clampRange times H's range there)
/// and H outside (same size and type as `heightMm`). Arguments as heightScaleFromShading(); throws InvalidInputError likewise.
/// `specular` (optional, CV_32F of the image's size): the highlight share removed per pixel
/// (ShadingFitOptions::highlightSoftness).
cv::Mat fitHeightToShading(const cv::Mat& image, const cv::Mat& heightMm, const cv::Mat& mask, const cv::Mat& depthM,
                           const cv::Mat& normals, const Intrinsics& k, const Light& light, double mmPerPixel,
                           const ShadingFitOptions& options = {}, const cv::Mat& specular = cv::Mat());

}  // namespace wrinkle
