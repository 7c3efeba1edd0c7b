/// \file detect/lines.hpp
/// Edge points traced into lines by 8-adjacency, and lines clustered into line
/// sets by spatial adjacency (paper section 3.2).
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace wrinkle {

/// One traced line: a connected set of edge pixels.
struct EdgeLine {
    std::vector<cv::Point> points;  ///< pixels of the line (8-connected)
    cv::Rect box;                   ///< bounding box of `points`
    double meanStrength = 0;        ///< mean edge strength (|g(p+1)-g(p-1)|) over the points
    double orientationDeg = 0;      ///< principal direction, degrees in [0, 180) (0 = horizontal, 90 = vertical)
    double extent = 0;              ///< length along the principal direction (px)
    double elongation = 1;          ///< sqrt of the ratio of the pixel covariance's eigenvalues (1 = round blob; straight lines: large)
    double contrast = 0;            ///< mean of strength / epsilon over the points (set by detectWrinkleRegions; 0 = unknown)
    std::string removedBy;          ///< "" when kept; else "short", "faint", "blob", "outside-face", "excluded", "brows", "eyes", "nose", "mouth"

    int length() const { return static_cast<int>(points.size()); }
};

/// Traces the nonzero pixels of `edges` (CV_8U) into 8-connected lines;
/// `strength` (CV_32F, optional) fills meanStrength. Lines are ordered by their
/// first pixel in raster order.
std::vector<EdgeLine> traceLines(const cv::Mat& edges, const cv::Mat& strength = cv::Mat());

/// Fills box, meanStrength, orientationDeg, extent and elongation of `line` from its points.
void updateLineStatistics(EdgeLine& line, const cv::Mat& strength = cv::Mat());

/// Joins collinear fragments into one line each (an extension of the paper's
/// 8-adjacency): lines with extent >= minExtent and elongation >= 2 whose
/// directions differ by at most maxAngleDeg, whose nearest end points are at most
/// maxGap px apart and whose end points lie within maxOffset px of the other's
/// axis. A furrow that noise or skin texture broke into pieces becomes one line
/// again; other lines pass unchanged. Order: joined lines at their first member's place.
std::vector<EdgeLine> chainCollinearLines(std::vector<EdgeLine> lines, double minExtent, double maxGap, double maxAngleDeg,
                                          double maxOffset, const cv::Mat& strength = cv::Mat());

/// Per line: the mean over its pixels of the luminance's orientation coherence, ((l1 - l2) /
/// (l1 + l2))^2 of the structure tensor (Sobel gradients after a Gaussian of sigma `gradientPx`,
/// < 0.3: none; their outer products Gaussian-weighted with sigma `integratePx`): near 1 where the
/// image runs one way (a furrow, a bundle of parallel crow's feet), low in isotropic texture (stubble,
/// pores, noise chained into a clump). `luminance`: CV_32F. Throws InvalidInputError on another type
/// or integratePx <= 0.
std::vector<double> lineCoherences(const cv::Mat& luminance, const std::vector<EdgeLine>& lines, double gradientPx = 1.0,
                                   double integratePx = 3.0);

/// Difference of two line directions in degrees, in [0, 90] (directions are axial: 0 = 180).
double axialAngleDifference(double aDeg, double bDeg);

/// Groups lines whose pixels come within `distance` px of each other (Euclidean,
/// single linkage) and whose directions (orientationDeg) differ by at most
/// `maxAngleDeg` (>= 90: direction ignored, the paper's spatial adjacency). Returns
/// one set id per line, ids 0..n-1 in order of first appearance.
std::vector<int> clusterLines(const std::vector<EdgeLine>& lines, cv::Size imageSize, double distance,
                              double maxAngleDeg = 90.0);

}  // namespace wrinkle
