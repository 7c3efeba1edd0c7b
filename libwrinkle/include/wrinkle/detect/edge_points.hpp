/// \file detect/edge_points.hpp
/// Wrinkle edge points by the paper's sign-change rule (section 3.2): along x,
/// pixel p is an edge point when the luminance gradients at p-1 and p+1 have
/// different signs and differ by more than epsilon; the same along y. This marks
/// the bottoms (and crests) of buckled skin, where shading turns over.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace wrinkle {
/// Options of the edge-point search (paper 3.2: groove rule with threshold epsilon).
struct EdgePointOptions {
    /// Fixed threshold on |g(p+1) - g(p-1)| in luminance units per pixel (luminance
    /// in [0, 1], central-difference gradients). <= 0 selects the scale-relative
    /// default below.
    double epsilon = 0.0;
    /// Scale-relative epsilon = epsilonSpreadFactor * 1.4826 * MAD of the gradient
    /// components (gx and gy pooled) inside the region of interest: robust to
    /// exposure changes, which scale gradients and wrinkles alike. Clipped pixels
    /// (luminance >= 0.985 or <= 0.015) are left out of the MAD.
    double epsilonSpreadFactor = 2.5;
    /// Lower bound of the scale-relative epsilon (luminance per pixel), so that a
    /// nearly flat image does not turn 8-bit quantisation into edges.
    double epsilonFloor = 1.0 / 255.0;
    /// Gaussian smoothing of the luminance before the gradients (sigma, px; 0 = none).
    double smoothSigma = 1.0;
    /// Hysteresis (an extension of the paper's single threshold): points that pass
    /// the rule with hysteresis * epsilon are kept when 8-connected to a point that
    /// passes it with epsilon, which bridges faint stretches of a furrow. 1 = paper.
    double hysteresis = 0.7;
    /// Locally scale-relative epsilon (an extension): > 0 = the gradient spread is
    /// also measured in tiles of this size (px) and interpolated between tile centres,
    /// and epsilon at a pixel = epsilonSpreadFactor * max(local spread,
    /// localMinShare * global spread). Shading turns a normal's tilt into luminance
    /// with a gain that varies over a face (large where the light grazes, small where
    /// it falls head-on), for pores and wrinkles alike; the local spread follows that
    /// gain, so grazing-lit skin texture no longer chains into long lines. 0 = one
    /// epsilon for the whole image (the paper).
    double localWindow = 0.0;
    double localMinShare = 0.5;  ///< lower bound of the local spread, share of the global one
};
/// Edge points of an image, the epsilon used and the gradient spread it was derived from.
struct EdgePointResult {
    cv::Mat edges;       ///< CV_8U: 1 = x rule, 2 = y rule, 3 = both, 0 = none
    cv::Mat strength;    ///< CV_32F: max |g(p+1) - g(p-1)| over the rules that fired (0 elsewhere)
    int strongCount = 0; ///< edge pixels above epsilon itself (the rest passed hysteresis * epsilon)
    double epsilon = 0;  ///< threshold used (the global one when localWindow > 0)
    cv::Mat epsilonMap;  ///< CV_32F per-pixel epsilon when localWindow > 0, else empty (epsilon everywhere)
    double spread = 0;   ///< 1.4826 * MAD of the gradient components inside the ROI
    int count = 0;       ///< number of edge pixels
    std::string report() const;
};

/// Luminance in [0, 1] (CV_32F, Rec. 601 weights) of a CV_8U / CV_16U / CV_32F image
/// with 1, 3 (BGR) or 4 (BGRA, alpha ignored) channels. 16-bit is scaled by 1/65535,
/// float is taken as [0, 1]. Throws InvalidInputError for empty images or other types.
cv::Mat luminance(const cv::Mat& image);

/// Applies the rule to `luminance` (CV_32F). `roi` (CV_8U, same size, optional):
/// edges only inside it, and the MAD is taken inside it. Images smaller than 3x3
/// give no edges. Throws InvalidInputError on a wrong type or size.
EdgePointResult detectEdgePoints(const cv::Mat& luminance, const EdgePointOptions& options = {},
                                 const cv::Mat& roi = cv::Mat());

}  // namespace wrinkle
