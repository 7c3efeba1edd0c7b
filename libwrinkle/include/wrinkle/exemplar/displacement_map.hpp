/// \file exemplar/displacement_map.hpp
/// Wrinkle height from a scan delivered as base mesh + displacement map (e.g.
/// the Lee Perry-Smith head: detail surface = base surface + d * normal). The
/// map also carries mid-frequency shape, so it is high-passed: the zero level
/// becomes the local (Gaussian-weighted, masked) mean of the map at a scale of
/// `highPassMm` on the skin, and the scale turns map units into millimetres.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "wrinkle/exemplar/height_bake.hpp"
#include "wrinkle/geometry/uv_raster.hpp"

namespace wrinkle {
/// How a displacement map becomes wrinkle height in mm (scale, zero level, high-pass).
struct DisplacementMapOptions {
    /// Millimetres of displacement per map unit, where the map is read as
    /// [0, 1] (8-bit value / 255, 16-bit / 65535). Must be > 0.
    double scaleMm = 0.0;
    /// Map value (in [0, 1]) of zero displacement, used when highPassMm == 0;
    /// < 0 = the median of the map over valid texels.
    double zeroLevel = -1.0;
    /// Gaussian sigma of the high-pass in mm on the skin (converted to texels with
    /// the median pitch); 0 = no high-pass (zeroLevel is subtracted instead).
    double highPassMm = 3.0;
};
/// What heightFromDisplacementMap() returns: the UV height image in mm and its statistics.
struct DisplacementHeight {
    cv::Mat heightMm;  ///< CV_32F, raster size, mm; NaN on invalid texels
    cv::Mat mask;      ///< CV_8U, 255 = valid
    double sigmaPx = 0;        ///< high-pass sigma used, texels
    double zeroLevel = 0;      ///< zero level used when not high-passed (map units)
    double minMm = 0, maxMm = 0, rmsMm = 0, p01Mm = 0, p99Mm = 0;  ///< statistics over valid texels
    std::string report() const;
};

/// Height image from `map` (8/16-bit or float, 1 or 3 channels: the first is used)
/// resampled to the raster size (area filter when shrinking). Texels outside the
/// raster's triangles are invalid. Throws InvalidInputError on an empty map or
/// a non-positive scale.
DisplacementHeight heightFromDisplacementMap(const cv::Mat& map, const UvRaster& raster, const TexelPitch& pitch,
                                             const DisplacementMapOptions& options);

/// Least-squares fit of the displacement scale from a tangent-space normal map of
/// the same detail: the detail normal in the tangent frame is proportional to
/// (-dh/dt, -dh/db, 1), so -n_x / n_z (slope along +u, mm per mm) should equal
/// scale * d(map)/dx / pitchX. Both sides are high-passed at `highPassMm`; only
/// the x (u) component is used (no ambiguity about the green channel's sign).
struct DisplacementScaleFit {
    double scaleMm = 0;      ///< mm per map unit (map read as [0, 1])
    double correlation = 0;  ///< correlation of the two slope fields (trust the fit only when high)
    int samples = 0;         ///< texels used
    std::string report() const;
};

/// `map` and `normalMap` (8-bit BGR, R = tangent x) in `raster`'s UV layout (resampled
/// to its size); `region` in raster pixels (empty = all). Throws InvalidInputError on
/// empty inputs or too few valid texels.
DisplacementScaleFit estimateDisplacementScale(const cv::Mat& map, const cv::Mat& normalMap, const UvRaster& raster,
                                               const TexelPitch& pitch, double highPassMm,
                                               const cv::Rect& region = cv::Rect());

}  // namespace wrinkle
