/// \file track/rgb_landmarks.hpp
/// 2D landmarks for the tracker from each frame's colour image (paper 4.1: "2D
/// sparse features detected from RGB images"): a 68-point detector (dlib by
/// default, detect/landmarks.hpp) run on a face box tracked from the last
/// frame's landmarks, with a face search near the last face every few frames and
/// after a loss (the whole image when there is no last face or that search fails),
/// written into Frame::landmarks for the tracker's landmark term
/// (TrackerOptions::landmarkWeight). The jaw contour (landmarks 0-16) follows the
/// silhouette rather than fixed skin points and is left out by default (NaN).
#pragma once

#include <memory>
#include <string>

#include "wrinkle/capture/frame.hpp"
#include "wrinkle/detect/landmarks.hpp"
#include "wrinkle/track/tracker.hpp"

namespace wrinkle {

/// Options of RgbLandmarker.
struct RgbLandmarkOptions {
    /// The search crop near the last face = the last landmarks' box grown by this fraction per
    /// side (a wider crop, 0.6, found worse boxes for the shape step on track_bench --real: 16-18 px
    /// worst frames against 5-7 px; a face outside the crop is found by the whole-image search).
    double boxMargin = 0.15;
    bool useJawContour = false;///< true: keep landmarks 0-16 (contour), else they are NaN
    int redetectEvery = 10;   ///< > 0: search for the face every n-th frame anyway (bounds a tracked box's drift)
    /// true: after a found face, the next frame's landmarks come from the detector's
    /// shape predictor alone (LandmarkDetector::detectInBox) on a box placed from the last
    /// landmarks' eye corners and nose (in the relation of the last searched box to them); the face
    /// search runs only on the first frame, after a loss (no face, or the landmarks' box
    /// changed size by more than maxBoxScaleChange) and every redetectEvery frames (near the
    /// last face: see searchFacePx). dlib at 640x480 with a 150 px face, thread CPU on a busy
    /// 2-core machine: the shape step about 0.6 ms, a search near the last face about 2 ms, a
    /// whole-image search about 20 ms; 0.8-0.9 ms per frame in all on track_bench --real.
    bool trackBox = true;
    double maxBoxScaleChange = 1.3;  ///< eye-corner distance ratio to the last frame's beyond which a tracked box counts as lost
    /// > 0: the searches near the last face (every redetectEvery frames, after a lost box) run on
    /// the crop scaled so that the last landmarks' box is about this many pixels wide (never
    /// enlarged; LandmarkDetector::detectInRegion), the landmarks at full resolution on the box
    /// found. dlib at 640x480 with a 150 px face: about 2 ms instead of about 20 ms for a
    /// whole-image search. 0: the crop at full size.
    double searchFacePx = 90;
    /// > 0: after a whole-image search that found no face, the next one runs this many frames
    /// later (the frames between get no landmarks, reason "no face ..."): a stream without a
    /// face dlib can see costs about a tenth of a search per frame, not a search. 0 or 1: every frame.
    int searchRetryFrames = 10;
    /// > 1: while a box is tracked, the shape step runs on every this-many-th frame only; the
    /// frames between get no landmarks (reason "landmarks on every n-th frame"; the tracker's
    /// landmark term is off there) and the next shape step starts from the last landmarks' box.
    int shapeEvery = 1;
};

/// The tracker's landmark term set for dlib's points (face-track run's landmarks, track_bench
/// --real --rgb-landmarks): weight 0.005 (unless `weight` > 0), a per-landmark detector-vs-rig
/// offset learned over 30 frames (dlib's points are not the rig's landmark vertices), Huber 3 px.
/// Weight 0.01 measured on track_bench --real-exact-only --sparsity 0, seeds 7 / 11 / 3: mean
/// vertex error 1.00 / 0.91 / 0.86 mm without landmarks, 0.73 / 0.89 / 0.83 with (0.02: 0.72 /
/// 1.00 / 0.89; 0.005: 0.77 / 0.88 / 0.82). 0.01 -> 0.005 once the depth rows average 3x3
/// pixels (TrackerOptions::fitDepthRadiusPx 1: less noise in them, so the landmarks' share
/// drops): see the README for the figures.
void useDlibLandmarkTerm(TrackerOptions& options, double weight = 0.0);

/// dlib's detector set for tracking (face-track run, track_bench --real --rgb-landmarks): the
/// shape predictor's first 12 of its 15 cascade levels (DlibLandmarkOptions::cascadeLevels,
/// unless already set). track_bench --real-exact-only --sparsity 0 --rgb-landmarks --lm-timing,
/// seed 3, the landmarkers in lockstep: 15 levels 0.85 ms per frame (thread CPU, searches 0.23 of
/// it), 12 levels 0.68 (x0.80), 10 levels 0.64 (x0.74); landmark error against the true landmark
/// vertices 4.05 / 4.15 / 4.32 px, and 10 levels lost the face on one frame (28.8 px worst frame,
/// 15 and 12 levels 9.1 / 9.3 px). Mean vertex error with landmarks, seeds 7 / 11 / 3, 12 levels:
/// see README "Tracking".
void useDlibTrackingOptions(DlibLandmarkOptions& options);

/// Counters of an RgbLandmarker.
struct RgbLandmarkStats {
    long long frames = 0, found = 0, noRgb = 0, fullSearches = 0, boxSearches = 0, tracked = 0, lost = 0;
    long long waited = 0;        ///< frames without a search after a failed one (searchRetryFrames)
    long long skipped = 0;       ///< frames left without landmarks between shape steps (shapeEvery)
    double seconds = 0.0;        ///< detector wall time
    double cpuSeconds = 0.0;     ///< detector CPU time of the calling thread
    double searchCpuSeconds = 0.0;///< the part of cpuSeconds spent in face searches (crop and whole image)
    /// "landmarks on 335 of 335 frames (0 without rgb, 1 full-image searches, 33 crop searches, 301
    /// tracked boxes, 0 lost), 0.6 ms/frame CPU (searches 0.1), 0.7 ms/frame wall"; with frames
    /// that waited for a search: "..., 0 lost, 90 waiting for the next search), ..."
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
    /// Forgets the tracked box (the next frame searches the whole image).
    void reset() { haveBox_ = false, waitFrames_ = 0; }

private:
    std::unique_ptr<LandmarkDetector> detector_;
    RgbLandmarkOptions opt_;
    RgbLandmarkStats stats_;
    std::string reason_;
    cv::Rect2f box_;         // the last landmarks' bounding box (all 68 points)
    bool haveBox_ = false;
    int waitFrames_ = 0;     // frames to go before the next whole-image search (searchRetryFrames)
    int sinceShape_ = 0;     // frames since the last shape step (shapeEvery)
    // The last landmarks' expression-stable frame (eye corners + nose: centre, outer eye-corner
    // distance), and the last searched face box in it (x, y offsets from the centre, width,
    // height, in units of that distance): a mouth opening does not stretch the tracked box.
    cv::Point2f stableCentre_{0, 0};
    float stableSize_ = 0;
    cv::Vec4f faceFromLandmarks_{0, 0, 1, 1};
    bool haveRelation_ = false;
};

}  // namespace wrinkle
