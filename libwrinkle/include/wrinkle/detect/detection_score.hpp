/// \file detect/detection_score.hpp
/// Scores detected wrinkle regions against ground-truth furrows (face-lab renders,
/// synthetic images): recall = share of wrinkles covered by a region, precision =
/// share of region area on ground-truth wrinkle neighbourhoods (issue 5 "Must show").
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "wrinkle/detect/wrinkle_regions.hpp"

namespace wrinkle {

/// One ground-truth wrinkle in image pixels.
struct TruthWrinkle {
    std::vector<cv::Point2f> centreline;  ///< visible centre-line samples (about 1 px apart), px
    cv::Rect box;                         ///< the furrow's box (where it has depth), px
};
/// Options of scoreDetection().
struct DetectionScoreOptions {
    /// A wrinkle counts as found when at least this share of its centre-line
    /// samples lies inside detected regions.
    double coverFraction = 0.5;
    /// Ground-truth neighbourhood of a wrinkle = its box grown by this many px
    /// (the synthesis neighbourhood, paper 3.3: 5 px).
    int neighbourhood = 5;
    bool autoRegionsOnly = true;  ///< score only automatic regions (user boxes are the user's call)
};
/// Recall / precision of detected regions against ground-truth wrinkles.
struct DetectionScore {
    int wrinkles = 0;          ///< ground-truth wrinkles with at least one visible sample
    int found = 0;             ///< of those, covered
    double recall = 0;         ///< found / wrinkles (1 when there are none)
    double precision = 0;      ///< |union of regions  n  union of grown truth boxes| / |union of regions| (1 when no regions)
    double maskPrecision = -1; ///< share of result.wrinkleMask pixels within `neighbourhood` + 2 px of `truthMask` (-1 without a truth mask)
    long long regionArea = 0;  ///< pixels in the union of scored regions
    std::string report() const;
};

/// Scores `result` against `truth`; `truthMask` (CV_8U furrow pixels, optional)
/// gives maskPrecision. Throws InvalidInputError when truthMask has another size.
DetectionScore scoreDetection(const DetectResult& result, const std::vector<TruthWrinkle>& truth,
                              const cv::Mat& truthMask = cv::Mat(), const DetectionScoreOptions& options = {});

}  // namespace wrinkle
