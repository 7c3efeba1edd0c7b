// Private helpers shared by the file-based frame sources.
#pragma once

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <string>

#include "detail/fs_query.hpp"
#include "wrinkle/capture/frame.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"

namespace wrinkle::detail {

/// The intrinsics given, else DIR/intrinsics.json, else Kinect defaults.
inline Intrinsics resolveIntrinsics(const std::string& dir, const std::optional<Intrinsics>& given) {
    if (given) return *given;
    const std::string path = (std::filesystem::path(dir) / "intrinsics.json").string();
    if (detail::pathExists(path)) return intrinsicsFromJson(readJson(path), path);
    return Intrinsics::kinect();
}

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

/// Final checks: sizes agree with each other and with the intrinsics; failures -> kCorrupt.
inline void checkFrame(Frame& frame) {
    if (frame.status != FrameStatus::kOk) {
        frame.depth.release();
        return;
    }
    if (frame.depth.empty()) {
        frame.status = FrameStatus::kDropped;
        frame.message = "no depth";
        return;
    }
    if (!frame.rgb.empty() && frame.rgb.size() != frame.depth.size()) {
        frame.status = FrameStatus::kCorrupt;
        frame.message = "rgb " + std::to_string(frame.rgb.cols) + "x" + std::to_string(frame.rgb.rows) +
                        " and depth " + std::to_string(frame.depth.cols) + "x" + std::to_string(frame.depth.rows) +
                        " sizes differ";
        frame.depth.release();
        frame.rgb.release();
        return;
    }
    if (frame.depth.cols != frame.intrinsics.width || frame.depth.rows != frame.intrinsics.height) {
        // Same camera at another resolution: rescale the intrinsics.
        const double s = static_cast<double>(frame.depth.cols) / frame.intrinsics.width;
        if (std::abs(frame.intrinsics.height * s - frame.depth.rows) < 1.0) {
            frame.intrinsics = frame.intrinsics.scaled(s);
        } else {
            frame.status = FrameStatus::kCorrupt;
            frame.message = "depth size does not match the intrinsics";
            frame.depth.release();
        }
    }
}

}  // namespace wrinkle::detail
