/// \file capture/frame.hpp
/// One RGB-D frame and the abstract source of frames (paper section 4: the Kinect
/// stream that feeds scan capture and online tracking).
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "wrinkle/camera.hpp"

namespace wrinkle {

/// What a source could deliver for one frame slot.
enum class FrameStatus {
    kOk,       ///< rgb (may be empty for depth-only sources) and depth present
    kDropped,  ///< the slot exists (timestamp known) but a file/stream frame is missing
    kCorrupt,  ///< the data exists but could not be decoded or has the wrong size
};

/// "ok", "dropped" or "corrupt".
const char* toString(FrameStatus s);

/// An RGB-D frame. Depth is registered to the colour image when both are present.
struct Frame {
    cv::Mat rgb;              ///< CV_8UC3 BGR, height x width; may be empty (depth-only)
    cv::Mat depth;            ///< CV_32F metres along +z, 0 = invalid; empty when not kOk
    double timestamp = 0.0;   ///< seconds (source clock; TUM: Unix time)
    long long index = 0;      ///< 0-based slot number in the stream
    Intrinsics intrinsics;    ///< of the depth image (and rgb when registered)
    FrameStatus status = FrameStatus::kOk;
    std::string message;      ///< why a frame is not kOk (names the file)
    std::vector<Eigen::Vector2d> landmarks;  ///< optional 2D landmarks in pixels (68 iBUG), may be empty

    bool ok() const { return status == FrameStatus::kOk && !depth.empty(); }
};

/// Counters a source keeps while it is read.
struct SourceStats {
    long long delivered = 0;   ///< frames returned by next()
    long long dropped = 0;     ///< of which kDropped
    long long corrupt = 0;     ///< of which kCorrupt
    long long unmatched = 0;   ///< source-specific: e.g. TUM depth entries with no rgb within tolerance
    long long noRgb = 0;       ///< ok frames delivered without a colour image (missing/undecodable/unmatched)
    long long skipped = 0;     ///< live devices: frames the device produced that were never read (reader too slow)
    std::vector<std::string> problems;  ///< one line per non-ok frame (first 100)
    /// One line per fact the user should know once, e.g. "depth 320x240, intrinsics.json
    /// 640x480: intrinsics scaled by 0.5" or where the intrinsics came from (first 100).
    std::vector<std::string> notes;
    /// Why the stream ended before its natural end ("" = it did not): a device that
    /// stopped delivering, a recording that stops early.
    std::string endReason;

    /// "delivered 300, dropped 2, corrupt 1, unmatched 0, no rgb 0" (+ ", skipped N" when N > 0)
    std::string report() const;
    /// Adds a note once (an identical note is not repeated).
    void note(const std::string& line);
};

/// A stream of frames. Implementations never throw from next() for a bad frame:
/// they return it with status kDropped/kCorrupt. Constructors/openers throw
/// IoError or InvalidInputError when the source itself is unusable.
class FrameSource {
public:
    virtual ~FrameSource() = default;
    /// Fills `frame` with the next slot; returns false at the end of the stream.
    virtual bool next(Frame& frame) = 0;
    /// Total number of slots when known, else -1 (live devices).
    virtual long long size() const { return -1; }
    /// A short description, e.g. "tum:/data/seq (300 frames)".
    virtual std::string describe() const = 0;
    const SourceStats& stats() const { return stats_; }

protected:
    /// Updates the counters for a frame about to be returned.
    void count(const Frame& frame);
    SourceStats stats_;
};

}  // namespace wrinkle
