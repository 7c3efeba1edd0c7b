// Private helpers shared by the file-based frame sources.
#pragma once

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>

#include "detail/fs_query.hpp"
#include "wrinkle/capture/frame.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"

namespace wrinkle::detail {

/// The intrinsics given, else DIR/intrinsics.json, else Kinect defaults; `from`
/// says which, for messages ("DIR/intrinsics.json", ...).
inline Intrinsics resolveIntrinsics(const std::string& dir, const std::optional<Intrinsics>& given,
                                    std::string* from = nullptr) {
    const std::string path = (std::filesystem::path(dir) / "intrinsics.json").string();
    if (given) {
        if (from) *from = "the given intrinsics";
        return *given;
    }
    if (detail::pathExists(path)) {
        if (from) *from = path;
        return intrinsicsFromJson(readJson(path), path);
    }
    if (from) *from = "the default Kinect intrinsics (no " + path + ")";
    return Intrinsics::kinect();
}

inline std::string sizeText(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

/// Loads a 16-bit depth PNG (units per metre) into `frame`; sets kDropped/kCorrupt on failure.
inline void loadDepth(const std::string& path, double unitsPerMetre, Frame& frame) {
    if (!detail::pathExists(path)) {
        frame.status = FrameStatus::kDropped;
        frame.message = fileMessage(path, "depth file missing");
        return;
    }
    cv::Mat raw;
    try {
        raw = readImageUnchanged(path);  // size limit checked before decoding
    } catch (const Error& e) {
        frame.status = FrameStatus::kCorrupt;
        frame.message = e.what();
        return;
    }
    if (raw.channels() != 1 || (raw.depth() != CV_16U && raw.depth() != CV_8U)) {
        frame.status = FrameStatus::kCorrupt;
        frame.message = fileMessage(path, "depth is not a 1-channel 16-bit image");
        return;
    }
    raw.convertTo(frame.depth, CV_32F, 1.0 / unitsPerMetre);
}

/// Loads an 8-bit colour image (optional). A missing or undecodable file leaves
/// rgb empty (the frame stays usable as depth-only) and says why in `message`.
inline void loadRgb(const std::string& path, Frame& frame) {
    if (path.empty()) return;
    if (!detail::pathExists(path)) {
        frame.message = fileMessage(path, "rgb file missing (depth only)");
        return;
    }
    try {
        frame.rgb = readColorImage(path);
    } catch (const Error& e) {
        frame.message = std::string(e.what()) + " (depth only)";
    }
}

/// Final checks: sizes agree with each other and with the intrinsics. A depth
/// image of another size than the intrinsics but the same aspect ratio is the same
/// camera at another resolution: the intrinsics are scaled and `stats` gets a note
/// naming the file, both sizes and where the intrinsics came from (`intrinsicsFrom`).
/// Other mismatches make the frame kCorrupt with a message naming the file(s) and
/// both sizes.
inline void checkFrame(Frame& frame, const std::string& depthPath, const std::string& rgbPath,
                       const std::string& intrinsicsFrom, SourceStats& stats) {
    if (frame.status != FrameStatus::kOk) {
        frame.depth.release();
        return;
    }
    if (frame.depth.empty()) {
        frame.status = FrameStatus::kDropped;
        frame.message = fileMessage(depthPath, "no depth");
        return;
    }
    const std::string depthSize = sizeText(frame.depth.cols, frame.depth.rows);
    if (!frame.rgb.empty() && frame.rgb.size() != frame.depth.size()) {
        frame.status = FrameStatus::kCorrupt;
        frame.message = "rgb " + rgbPath + " is " + sizeText(frame.rgb.cols, frame.rgb.rows) + " but depth " +
                        depthPath + " is " + depthSize + ": sizes differ";
        frame.depth.release();
        frame.rgb.release();
        return;
    }
    const Intrinsics k = frame.intrinsics;  // a copy: frame.intrinsics may be replaced below
    if (frame.depth.cols != k.width || frame.depth.rows != k.height) {
        const std::string both = "depth " + depthPath + " is " + depthSize + " but " + intrinsicsFrom + " is for " +
                                 sizeText(k.width, k.height);
        const double s = static_cast<double>(frame.depth.cols) / k.width;
        if (k.width > 0 && k.height > 0 && std::abs(k.height * s - frame.depth.rows) < 1.0) {
            frame.intrinsics = k.scaled(s);
            char factor[32];
            std::snprintf(factor, sizeof factor, "%g", s);
            // One note per size (naming the first file of that size).
            const std::string sizes = " is " + depthSize + " but " + intrinsicsFrom + " is for " + sizeText(k.width, k.height);
            bool noted = false;
            for (const auto& n : stats.notes) noted = noted || n.find(sizes) != std::string::npos;
            if (!noted)
                stats.note(both + ": intrinsics scaled by " + factor + " for this and every later frame of this size");
        } else {
            frame.status = FrameStatus::kCorrupt;
            frame.message = both + " (another aspect ratio: fix the intrinsics or the images)";
            frame.depth.release();
            frame.rgb.release();
        }
    }
}

}  // namespace wrinkle::detail
