/// \file detect/wrinkle_regions.hpp
/// Salient wrinkle region detection (paper section 3.2): edge points -> lines ->
/// short and facial-feature lines removed -> line sets by spatial adjacency ->
/// bounding boxes = wrinkle regions, plus user rectangles; and the "wrinkle
/// neighbourhood" mask that synthesis keeps heights in (paper 3.3: 5 px).
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "wrinkle/detect/edge_points.hpp"
#include "wrinkle/detect/feature_mask.hpp"
#include "wrinkle/detect/landmarks.hpp"
#include "wrinkle/detect/lines.hpp"
#include "wrinkle/progress.hpp"

namespace wrinkle {
/// Options of detectWrinkleRegions() (paper 3.2); pixel sizes <= 0 are relative to the face width.
struct DetectOptions {
    EdgePointOptions edges;        ///< epsilon (scale-relative by default), smoothing
    FeatureMaskOptions features;   ///< facial feature polygons and margins
    /// Lines whose extent (length along their principal direction) is shorter are dropped. <= 0: max(minLineLengthFloor, minLineLengthFace * face width).
    int minLineLength = 0;
    double minLineLengthFace = 0.06;  ///< relative minimum line length (fraction of face width)
    int minLineLengthFloor = 8;       ///< px
    /// Lines with more pixels per pixel of extent are dropped as "blob": noise and
    /// skin texture chain into wiggly clumps (0 = off; off by default: on face-lab
    /// renders furrow lines are thick, both flanks plus hysteresis, and any useful
    /// limit cost more recall than it gained precision).
    double maxPixelsPerLength = 0.0;
    /// Lines whose contrast (mean edge strength / epsilon at their pixels) is below
    /// this are dropped as "faint", unless their elongation is at least
    /// faintElongation (a long straight faint furrow is kept; noise that chained into
    /// a clump just above epsilon is not). 0 = off.
    double minLineContrast = 1.15;
    double faintElongation = 5.0;
    /// Collinear fragments are joined into one line before the length test
    /// (chainCollinearLines): gap up to chainGapFace x face width (0 = off), pieces
    /// of at least chainMinShare x the minimum length, directions within
    /// chainMaxAngleDeg, end points within chainMaxOffset px of the other's axis.
    double chainGapFace = 0.015;
    double chainMinShare = 0.3;
    double chainMaxAngleDeg = 20.0;
    double chainMaxOffset = 3.0;
    /// Lines closer than this are one line set. <= 0: clusterDistanceFace * face width (at least 4 px).
    double clusterDistance = 0;
    double clusterDistanceFace = 0.05;
    /// Tile size of the locally scale-relative epsilon (EdgePointOptions::localWindow)
    /// as a fraction of the face width, used when edges.localWindow is 0 (0 = global epsilon).
    double localWindowFace = 0.2;
    /// Lines join a set only when their directions differ by at most this (degrees;
    /// >= 90 = the paper's purely spatial adjacency). Wrinkles of one set run roughly
    /// parallel (forehead lines); a perpendicular neighbour (a frown line below the
    /// forehead lines, a lip-corner line beside a nasolabial fold) starts its own set
    /// instead of stretching one box over empty skin.
    double clusterMaxAngleDeg = 30.0;
    /// Margin added around each line set's bounding box (px). < 0: regionMarginFace * face width.
    double regionMargin = -1;
    double regionMarginFace = 0.015;
    int neighbourhood = 5;        ///< wrinkle neighbourhood: kept lines dilated by this radius (px; paper 3.3: 5)
    bool restrictToFace = true;   ///< search only inside the landmarks' face area
    std::vector<cv::Rect> userBoxes;  ///< user rectangles (px): added as regions; their lines are kept even on features
    bool fillUserBoxes = false;   ///< true: a user box is all wrinkle neighbourhood; false: only its lines, dilated
    cv::Mat excludeMask;          ///< CV_8U, same size as the image, nonzero = never a wrinkle (optional)
    /// Optional CV_32F of the image's size, > 0 where known: the luminance the wrinkle-free face's
    /// own shape gives (e.g. the face mesh's Lambertian shading under the photo's light). A kept line
    /// whose trough or crest this shading explains by more than maxShadingShare
    /// (detect/shading_edges.hpp, lineShadingShares) is the face's shape, not a wrinkle (the side of the
    /// nose, the alar groove), and removed as "shading" (lines in user boxes are kept).
    cv::Mat shading;
    /// Kept lines whose mean orientation coherence (lineCoherences, sigmas coherenceGradientPx and
    /// coherenceIntegratePx) is below this, whose contrast is below incoherentContrast and whose
    /// elongation is below faintElongation are removed as "incoherent": stubble, pores and noise chained
    /// into a weak round clump, where the image runs no one way (0 = off, the default here; the
    /// wrinkle-synth pipeline sets WrinkleSynthOptions::minLineCoherence). A strong clump (crow's feet)
    /// or a long line is kept. Lines in user boxes are kept.
    double minLineCoherence = 0.0;
    double incoherentContrast = 1.4;
    double coherenceGradientPx = 1.0;
    double coherenceIntegratePx = 3.0;
    double maxShadingShare = 0.4;
    double shadingSigmaPx = 2.0;  ///< lineShadingShares' smoothing
};

/// One wrinkle region: a line set's box (or a user box) and its lines' statistics.
struct DetectedRegion {
    cv::Rect box;                 ///< pixels, clipped to the image
    std::string source;           ///< "auto" or "user" ("mask": a region runWrinkleSynth added for a given wrinkle mask)
    int lines = 0;                ///< number of kept lines in the box's set
    int pixels = 0;               ///< total edge pixels of those lines
    double meanStrength = 0;      ///< mean |g(p+1)-g(p-1)| over those pixels
    double orientationDeg = 0;    ///< length-weighted mean line direction, degrees in [0, 180)
    double longestLine = 0;       ///< extent of the longest line (px)
};
/// What detectWrinkleRegions() returns: regions, the wrinkle neighbourhood mask, lines kept and removed.
struct DetectResult {
    std::vector<DetectedRegion> regions;   ///< auto regions (largest first), then user boxes
    cv::Mat wrinkleMask;                  ///< CV_8U 255/0: kept lines dilated by `neighbourhood` (+ filled user boxes)
    std::vector<EdgeLine> keptLines;      ///< lines that form regions
    std::vector<EdgeLine> removedLines;   ///< with removedBy set (a line clipped by a feature mask appears in both lists)
    EdgePointResult edges;                ///< edge points, epsilon used, gradient spread
    FaceLandmarks landmarks;              ///< as given
    FeatureMasks features;                ///< empty when there were no landmarks
    cv::Size imageSize;
    int minLineLengthUsed = 0;
    double clusterDistanceUsed = 0, regionMarginUsed = 0;
    double localWindowUsed = 0;      ///< px tile of the local epsilon (0 = one epsilon)
    double chainGapUsed = 0;         ///< px gap over which collinear fragments were joined (0 = none)
    double minLineContrastUsed = 0, clusterMaxAngleUsed = 0;  ///< as in DetectOptions
    std::string reason;                   ///< why there are no automatic regions ("" when there are)
    double seconds = 0;                   ///< wall time of the detection (landmarks excluded)

    /// One line: "7 regions (6 auto, 1 user), 23 lines kept, 41 removed (...), eps 0.012 ..."
    std::string report() const;
};

/// Detects wrinkle regions in `image` (CV_8U/16U/32F, 1/3/4 channels, BGR) using
/// `landmarks` for the face area and feature removal. Without landmarks
/// (found() == false) no automatic regions are made (reason says why) and only
/// user boxes are returned. An image smaller than 3x3 or without edge points
/// gives an empty result with a reason. Throws InvalidInputError for an empty
/// image, an unsupported type, a bad option or an exclude mask of the wrong size.
DetectResult detectWrinkleRegions(const cv::Mat& image, const FaceLandmarks& landmarks,
                                  const DetectOptions& options = {}, const ProgressCallback& progress = {});

/// Convenience: runs `detector` on `image` first (its time is in result.landmarks.seconds).
DetectResult detectWrinkleRegions(const cv::Mat& image, LandmarkDetector& detector,
                                  const DetectOptions& options = {}, const ProgressCallback& progress = {});

}  // namespace wrinkle
