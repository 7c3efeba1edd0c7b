/// \file detect/feature_mask.hpp
/// Face and facial-feature areas from 68 landmarks (paper section 3.2: lines
/// "around mouth, lips, eye brows and nose" are removed, because they come from
/// colour or lighting changes rather than wrinkles). Each feature is a polygon
/// grown by a margin relative to the face size.
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "wrinkle/detect/landmarks.hpp"

namespace wrinkle {

/// The masked facial features; kFeatureNone marks pixels outside all of them.
enum class FacialFeature : int { None = 0, Brows = 1, Eyes = 2, Nose = 3, Mouth = 4 };
/// "brows", "eyes", "nose", "mouth" or "none".
std::string featureName(FacialFeature f);
/// Options of the facial-feature masks (eyes, brows, nose, mouth polygons from 68 landmarks, paper 3.2).
struct FeatureMaskOptions {
    /// Growth of every feature polygon, as a fraction of the face width
    /// (FaceLandmarks::faceWidth(), ~2.2x the inter-ocular distance).
    double margin = 0.04;
    double eyeMargin = 0.06;        ///< eye outline stretched up (and 0.7x down) by this fraction of face width: the eyelids' folds
    double eyeCornerMargin = 0.012; ///< growth of the stretched eye outline in every direction (small: crow's feet start at the corners)
    double mouthMargin = 0.05;  ///< growth of the lip polygon, fraction of face width
    /// Brow polygon = the brow landmarks plus the same points moved this fraction
    /// of the way towards the eye centre (iBUG brow points follow the brow's upper edge).
    double browDepth = 0.5;
    /// Forehead height above the brows, in units of the brow-to-nose-base distance
    /// (facial thirds), for the face area.
    double foreheadHeight = 0.9;
    /// The face area is shrunk by this fraction of the face width so that the
    /// silhouette (face vs background) and the hairline are not searched.
    double faceInset = 0.03;
};

/// Per-pixel feature labels and the face area for one image.
struct FeatureMasks {
    cv::Mat labels;  ///< CV_8U, FacialFeature values; None outside features
    cv::Mat face;    ///< CV_8U, 255 inside the face area (jaw outline + forehead, inset), else 0
    /// Polygons per feature (index = FacialFeature; two per brow/eye feature, one
    /// for nose and mouth) before growth by the margin.
    std::array<std::vector<std::vector<cv::Point>>, 5> polygons;
    std::vector<cv::Point> faceOutline;  ///< face area outline before the inset
    double faceWidth = 0;                ///< px, the size the relative margins refer to
};

/// Rasterises the masks for an image of `size`. Throws InvalidInputError when
/// `landmarks` has no points.
FeatureMasks buildFeatureMasks(const FaceLandmarks& landmarks, cv::Size size, const FeatureMaskOptions& options = {});

}  // namespace wrinkle
