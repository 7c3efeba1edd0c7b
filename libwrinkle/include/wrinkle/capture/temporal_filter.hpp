/// \file capture/temporal_filter.hpp
/// Temporal depth smoothing: a weighted average over the last k depth frames
/// (paper 4.1, k = 5 by default), invalid pixels excluded, with a motion gate so
/// that a moving head does not leave ghosts, plus optional bilateral filtering.
#pragma once

#include <vector>
#include <opencv2/core.hpp>

namespace wrinkle {

/// Options of TemporalDepthFilter. Defaults: the paper's k = 5.
struct TemporalFilterOptions {
    int frames = 5;             ///< k: frames averaged (1 = no temporal smoothing), at most 64
    /// Weight of a frame `a` frames old = decay^a (1 = plain average). 0.3 by
    /// default: measured on rendered moving heads (track_bench), a plain 5-frame
    /// average lags the motion (pose error x2-3) while 0.3 keeps the lag small.
    double decay = 0.3;
    double maxDeviation = 0.004;///< m; older samples further than this from the newest are excluded (motion gate; <= 0 = off)
    bool fillHoles = false;     ///< true: a pixel invalid in the newest frame takes the average of older valid samples
    double bilateralSigmaSpace = 0.0;  ///< px; > 0 runs a bilateral filter on the result (cv::bilateralFilter)
    double bilateralSigmaDepth = 0.005;///< m; range sigma of the bilateral filter
};

/// Keeps the last k frames and returns their average for each new one.
class TemporalDepthFilter {
public:
    /// Throws InvalidInputError for frames < 1, decay <= 0.
    explicit TemporalDepthFilter(const TemporalFilterOptions& options = {});

    /// Adds `depth` (CV_32F metres, 0 = invalid; copied) and returns the smoothed
    /// newest frame. Only pixels inside `roi` are averaged (empty = all); outside it
    /// the result is the newest frame. A frame of another size restarts the history.
    cv::Mat push(const cv::Mat& depth, const cv::Rect& roi = cv::Rect());

    /// Same, but returns only the smoothed `roi` (roi.size(); empty roi = whole
    /// image): the tracker's form, which touches no pixel outside the face region. The
    /// frame is kept only within kCroppedKeepMarginPx of `roi` (the tracker's region moves a
    /// few pixels per frame; copying the whole 640x480 frame was about a tenth of its time): a
    /// later region reaching past that margin sees no older samples there.
    cv::Mat pushCropped(const cv::Mat& depth, const cv::Rect& roi);
    static constexpr int kCroppedKeepMarginPx = 64;

    /// Forgets the history (e.g. after a dropped stream or a re-initialization).
    void reset() { count_ = 0; }
    int size() const { return count_; }
    const TemporalFilterOptions& options() const { return opt_; }

private:
    TemporalFilterOptions opt_;
    void add(const cv::Mat& depth, const cv::Rect& keep = cv::Rect());  // keep: the region copied (empty = all)
    cv::Mat bilateral(const cv::Mat& out) const;
    const cv::Mat& age(int a) const { return ring_[(head_ + static_cast<int>(ring_.size()) - a) % ring_.size()]; }
    void smooth(const cv::Rect& roi, cv::Mat& out, int ox, int oy) const;
    const cv::Rect& keptAt(int a) const { return kept_[(head_ + static_cast<int>(kept_.size()) - a) % kept_.size()]; }
    std::vector<cv::Mat> ring_;  // k preallocated frames
    std::vector<cv::Rect> kept_; // per frame: the region copied into it (the rest is stale)
    int head_ = 0, count_ = 0;
};

}  // namespace wrinkle
