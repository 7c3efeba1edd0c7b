// Private: removeSpecular() (specular.hpp) in its two steps, so that a caller that needs two
// removals differing only in the local skin colour (SpecularOptions::localSkinPx) and the
// smoothing computes the global pass once: the pipeline's light stage (one removal for the light
// and the synthesis, one for the depth scale, WrinkleSynthOptions::depthSkinColourPx).
#pragma once

#include <opencv2/core.hpp>

#include "wrinkle/synth/specular.hpp"

namespace wrinkle::detail {

/// The global pass: the skin colour A (per-channel median of the linear colour over the mask)
/// and s per pixel with it, not yet smoothed. Validates the photo, the mask and every option.
struct SpecularPass {
    double gamma = 0;      ///< the options' gamma the pass was made with
    double lut[256] = {};  ///< (value / 255)^gamma
    double skin[3] = {0, 0, 0};
    cv::Mat specular;      ///< CV_32F, s per pixel (0 off the mask)
};
SpecularPass specularFirstPass(const cv::Mat& bgr, const cv::Mat& mask, const SpecularOptions& o);

/// The rest of removeSpecular() from `first`, made from the same photo and mask with the same
/// gamma (else InvalidInputError): the local skin colour's second solve (o.localSkinPx), the
/// smoothing (o.smoothPx) and the diffuse image. specularFinish(specularFirstPass(b, m, o), b, m, o)
/// is removeSpecular(b, m, o).
DiffuseImage specularFinish(const SpecularPass& first, const cv::Mat& bgr, const cv::Mat& mask, const SpecularOptions& o);

}  // namespace wrinkle::detail
