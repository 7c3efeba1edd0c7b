/// \file wrinklemap/wrinkle_map_io.hpp
/// Files of a wrinkle map (wrinklemap/wrinkle_map.hpp):
///  - displacement: OpenEXR, 32-bit float, channel `h` (mm along the normal) and
///    channel `mask` (the region mask, 0..1);
///  - tangent-space normal map: 16-bit RGB PNG (R = x along u, G = y along v,
///    B = z out of the skin; (n + 1) / 2 * 65535).
/// A rig folder lists them per expression (rig_io.hpp, "wrinkled": {"map": ...}).
#pragma once

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>

#include "wrinkle/wrinklemap/wrinkle_map.hpp"
#include "wrinkle/face_mesh.hpp"

namespace wrinkle {

/// Where a map's files are and what the manifest says about them.
struct WrinkleMapFiles {
    std::string displacement;  ///< EXR path (relative to the rig folder in the manifest, absolute after reading)
    std::string normal;        ///< 16-bit PNG path (may be empty: no normal map)
    int width = 0, height = 0; ///< texels
    double mmPerTexel = 0;
    double maxAbsMm = 0;       ///< largest |h|, mm

    bool empty() const { return displacement.empty(); }
    /// The manifest entry: {"displacement", "channel": "h", "maskChannel": "mask",
    /// "normal", "width", "height", "mmPerTexel", "maxAbsMm", "units": "mm"}.
    nlohmann::json toJson() const;
    /// Parses a manifest entry (paths joined to `dir`); throws InvalidInputError
    /// naming `what` (the manifest) on missing or bad fields.
    static WrinkleMapFiles fromJson(const nlohmann::json& j, const std::string& dir, const std::string& what);
};

/// Writes `map` as `dir`/`stem`.exr (h, mask) and, when `mesh` (the rig neutral,
/// for the tangent frames) is given, `dir`/`stem`_normal.png, each atomically.
/// Returns the entry with paths relative to `dir` (for the manifest). Throws
/// InvalidInputError on an invalid map, IoError when a file cannot be written.
WrinkleMapFiles writeWrinkleMap(const std::string& dir, const std::string& stem, const WrinkleMap& map,
                                const FaceMesh* mesh = nullptr);

/// Reads a map back (the displacement and mask; name from `name`). Checks that
/// the EXR exists and decodes (IoError: missing, truncated), has the channel `h`
/// and, when files.width/height are set, that size (InvalidInputError: wrong size,
/// naming the file, both sizes). When files.normal is set, that file must exist
/// and be a 16-bit 3-channel PNG of the same size (IoError / InvalidInputError).
WrinkleMap readWrinkleMap(const WrinkleMapFiles& files, const std::string& name = "");

/// Reads the 16-bit normal map of `files` (CV_16UC3, BGR) with the checks above.
cv::Mat readWrinkleNormalMap(const WrinkleMapFiles& files);

}  // namespace wrinkle
