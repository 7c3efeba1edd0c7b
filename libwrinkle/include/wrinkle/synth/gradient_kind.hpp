/// \file synth/gradient_kind.hpp
/// What a gradient image is (issue 18): the route synthesis takes follows the kind
/// declared for the input and for the exemplar set instead of guessing it.
///  - Luminance: the Sobel gradient of a photo's luminance (synth/gradient.hpp), in
///    luminance units per pixel; its relation to the height depends on the light.
///  - HeightSobel / HeightCentral: the gradient of a height image in mm per pixel, as
///    3x3 Sobel / 8 or as central differences (h[x+1] - h[x-1]) / 2.
///  - SlopeCentral: central differences in mm per mm, (h[x+1] - h[x-1]) / (2 * pitch), the
///    surface slope (e.g. `facelab patch`'s gradient.exr): HeightCentral divided by the pitch,
///    so it becomes HeightCentral only with the input's pitch (SynthOptions::inputMmPerPixel, or
///    the exemplars' when that is 0). Tagged height-central instead, a 0.25 mm/px slope would
///    read 4x too steep and the heights come out 4x too deep.
/// Declared as the EXR string attribute kGradientKindAttribute of a gradient EXR, the
/// manifest field "gradientKind" of an exemplar set, or `wrinkle-synth synth --input-kind`.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace wrinkle {

enum class GradientKind {
    Unknown,        ///< not declared
    Luminance,      ///< photo: Sobel of the luminance
    HeightSobel,    ///< height, mm/px, Sobel / 8
    HeightCentral,  ///< height, mm/px, central differences
    SlopeCentral    ///< height, mm per mm (slope), central differences
};

/// EXR string attribute naming the kind of a gradient EXR (values: toString()).
constexpr const char* kGradientKindAttribute = "wrinkleGradientKind";
/// EXR string attribute with the pitch of a gradient EXR in mm per pixel (a decimal number),
/// e.g. "0.25": `wrinkle-synth synth` takes it as --mm-per-pixel when that is not given.
constexpr const char* kMmPerPixelAttribute = "wrinkleMmPerPixel";

/// "unknown", "luminance", "height-sobel", "height-central" or "slope-central".
const char* toString(GradientKind kind);
/// Parses toString()'s names ("photo" = luminance); throws InvalidInputError naming
/// `what` and the accepted names otherwise.
GradientKind parseGradientKind(const std::string& name, const std::string& what);
/// True for HeightSobel, HeightCentral and SlopeCentral.
inline bool isHeightKind(GradientKind k) {
    return k == GradientKind::HeightSobel || k == GradientKind::HeightCentral || k == GradientKind::SlopeCentral;
}

/// The gradient of a CV_32F height image (mm) in mm per pixel with the operator of a
/// height kind (HeightSobel: synth/gradient.hpp's sobelGradient; HeightCentral:
/// central differences, one-sided at the border). InvalidInputError for other kinds.
void heightGradient(const cv::Mat& heightMm, GradientKind kind, cv::Mat& gx, cv::Mat& gy);

/// A CV_32FC2 height gradient of `kind` converted to the Sobel / 8 operator's values in mm
/// per pixel (HeightCentral: the 1-2-1 smoothing across each derivative, which is what Sobel
/// adds to central differences; SlopeCentral: the same after multiplying by `mmPerPixel`, the
/// input's pitch, which must then be > 0; other kinds: returned as is, shared).
cv::Mat sobelEquivalent(const cv::Mat& gradientXY, GradientKind kind, double mmPerPixel = 0);

}  // namespace wrinkle
