/// \file synth/exemplar_set.hpp
/// Exemplars for gradient-domain texture synthesis (paper 3.1 output, 3.3 input):
/// pairs of a gradient image G_e (gx, gy) and a height image H_e (mm) with a
/// validity mask, and the set of them that synthesis searches.
///
/// On disk an exemplar set is a folder: one EXR per exemplar with channels
/// `gx`, `gy`, `h` (mm) and `mask` (1 valid, 0 invalid), plus `manifest.json`:
/// \code
/// { "format": "wrinkle-exemplar-set", "version": 1, "lambdaHint": 10, "gradientKind": "luminance",
///   "provenance": {...}, "meta": {...},
///   "exemplars": [ { "name": "forehead_r030", "file": "00_forehead_r030.exr",
///                    "mmPerPixel": 0.25, "rotationDeg": 30, "width": 256, "height": 256,
///                    "meta": {...} } ] }
/// \endcode
/// "gradientKind" (synth/gradient_kind.hpp: luminance, height-sobel, height-central)
/// declares what the exemplars' gx, gy are; absent = not declared (synthesis then
/// tells a height gradient from a texture gradient by comparing gx, gy with h's).
/// Synthesis may cache per-set data (nearest-neighbour tables) in the same folder
/// under names starting with `cache_`; they are safe to delete.
#pragma once

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "wrinkle/synth/gradient_kind.hpp"

namespace wrinkle {

/// One exemplar: gradient and height images of the same size.
struct Exemplar {
    std::string name;       ///< short identifier, e.g. "forehead_r030"
    cv::Mat gx, gy;         ///< CV_32F gradient images (Sobel of luminance, see synth/gradient.hpp)
    cv::Mat h;              ///< CV_32F height image in mm
    cv::Mat mask;           ///< CV_8U, nonzero = valid texel; empty = all valid
    double mmPerPixel = 0.25;  ///< pixel pitch of the exemplar, mm per pixel
    double rotationDeg = 0.0;  ///< rotation applied to the source crop (informational)
    nlohmann::json meta = nlohmann::json::object();  ///< free-form provenance (source, crop, stats)

    int width() const { return h.cols; }
    int height() const { return h.rows; }
    /// Mask with 255 on valid texels (all 255 when `mask` is empty).
    cv::Mat validMask() const;

    /// Throws InvalidInputError (prefixed by `what`) when planes are empty, not
    /// CV_32F/CV_8U, of different sizes, non-finite on valid texels, or
    /// mmPerPixel is not positive.
    void validate(const std::string& what = "exemplar") const;
};

/// A set of exemplars (typically one forehead crop at six rotations).
struct ExemplarSet {
    std::vector<Exemplar> exemplars;
    double lambdaHint = 10.0;   ///< suggested lambda of Eq. 1 for this set
    GradientKind gradientKind = GradientKind::Unknown;  ///< what every exemplar's gx, gy are (manifest "gradientKind")
    nlohmann::json meta = nlohmann::json::object();  ///< free-form provenance of the whole set
    std::string folder;         ///< folder it was loaded from / saved to ("" when in memory)

    int size() const { return static_cast<int>(exemplars.size()); }
    /// True when the exemplars' own gradients can share one light in the image frame: every
    /// exemplar has the same rotationDeg, or its meta says it was relit (relightExemplar).
    /// A rotated copy of a shaded crop carries the crop's light rotated with it, so the texture
    /// gradients of the paper's set (one crop at 0, 30, ..., 150 deg) disagree about the light
    /// by up to 150 deg and no single photo matches them all (issue 18).
    bool texturesShareOneLight() const;
    bool empty() const { return exemplars.empty(); }

    /// Throws InvalidInputError when the set is empty or any exemplar is invalid.
    void validate(const std::string& what = "exemplar set") const;

    /// Reads a set folder (manifest.json + EXRs). Throws IoError / InvalidInputError
    /// naming the file and the problem (missing channel, size mismatch, NaN).
    static ExemplarSet load(const std::string& folder);

    /// Writes the folder (created when missing): EXRs first, manifest last, each
    /// atomically. Validates first; throws IoError naming the file on failure.
    void save(const std::string& folder) const;
};

}  // namespace wrinkle
