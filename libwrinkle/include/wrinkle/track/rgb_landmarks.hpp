/// \file track/rgb_landmarks.hpp
/// 2D landmarks for the tracker from each frame's colour image (paper 4.1: "2D
/// sparse features detected from RGB images"): a 68-point detector (dlib by
/// default, detect/landmarks.hpp) run on a face box tracked from the last
/// frame's landmarks (the whole image when there is none or the box lost the
/// face), written into Frame::landmarks for the tracker's landmark term
/// (TrackerOptions::landmarkWeight). The jaw contour (landmarks 0-16) follows the
/// silhouette rather than fixed skin points and is left out by default (NaN).
#pragma once

#include <memory>
#include <string>

#include "wrinkle/capture/frame.hpp"
#include "wrinkle/detect/landmarks.hpp"

namespace wrinkle {

/// Options of RgbLandmarker.
struct RgbLandmarkOptions {
    double boxMargin = 0.6;   ///< the search crop = the last landmarks' box grown by this fraction per side
    bool useJawContour = false;///< true: keep landmarks 0-16 (contour), else they are NaN
    int redetectEvery = 10;   ///< > 0: search for the face every n-th frame anyway (bounds a tracked box's drift)
    /// true: after a found face, the next frame's landmarks come from the detector's
    /// shape predictor alone (LandmarkDetector::detectInBox) on a box placed from the last
    /// landmarks' eye corners and nose (in the relation of the last searched box to them); the face
    /// search runs only on the first frame, after a loss (no face, or the landmarks' box
    /// changed size by more than maxBoxScaleChange) and every redetectEvery frames.
    /// dlib at 640x480: about 1 ms per frame instead of about 9 ms.
    bool trackBox = true;
    double maxBoxScaleChange = 1.3;  ///< eye-corner distance ratio to the last frame's beyond which a tracked box counts as lost
};

/// Counters of an RgbLandmarker.
struct RgbLandmarkStats {
    long long frames = 0, found = 0, noRgb = 0, fullSearches = 0, boxSearches = 0, tracked = 0, lost = 0;
    double seconds = 0.0;  ///< detector wall time
    /// "landmarks on 330 of 335 frames (0 without rgb, 2 full-image searches, 328 tracked boxes, 0 lost), 1.1 ms/frame"
    std::string report() const;
};

/// Detects landmarks frame by frame on a tracked face box. One per stream (it
/// keeps the last box); not thread-safe.
class RgbLandmarker {
public:
    /// `detector` must not be null (InvalidInputError).
    explicit RgbLandmarker(std::unique_ptr<LandmarkDetector> detector, const RgbLandmarkOptions& options = {});
    ~RgbLandmarker();
    /// Sets frame.landmarks (68 points, NaN where unused) and returns true, or
    /// clears them and returns false (no rgb, not ok, or no face; see lastReason()).
    bool annotate(Frame& frame);
    /// Why the last annotate() returned false ("" after a success).
    const std::string& lastReason() const { return reason_; }
    const RgbLandmarkStats& stats() const { return stats_; }
    /// Forgets the tracked box.
    void reset() { haveBox_ = false; }

private:
    std::unique_ptr<LandmarkDetector> detector_;
    RgbLandmarkOptions opt_;
    RgbLandmarkStats stats_;
    std::string reason_;
    cv::Rect2f box_;         // the last landmarks' bounding box (all 68 points)
    bool haveBox_ = false;
    // The last landmarks' expression-stable frame (eye corners + nose: centre, outer eye-corner
    // distance), and the last searched face box in it (x, y offsets from the centre, width,
    // height, in units of that distance): a mouth opening does not stretch the tracked box.
    cv::Point2f stableCentre_{0, 0};
    float stableSize_ = 0;
    cv::Vec4f faceFromLandmarks_{0, 0, 1, 1};
    bool haveRelation_ = false;
};

}  // namespace wrinkle
