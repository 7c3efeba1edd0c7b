// The stages of runWrinkleSynth (pipeline/wrinkle_synth_pipeline.hpp), one file each:
// landmarks, detection (paper 3.2), pitch and light, synthesis (3.3, Eq. 1), the height's
// scale from the photo's shading; wrinkle_synth_pipeline.cpp runs them and displaces.
#pragma once

#include <chrono>
#include <opencv2/core.hpp>
#include <string>

#include "wrinkle/pipeline/height_from_shading.hpp"
#include "wrinkle/pipeline/wrinkle_synth_pipeline.hpp"
#include "wrinkle/render/renderer.hpp"

namespace wrinkle::detail {

using PipelineClock = std::chrono::steady_clock;
inline double secondsSince(PipelineClock::time_point t) {
    return std::chrono::duration<double>(PipelineClock::now() - t).count();
}

/// What every stage reads: the job, its options and what was derived from them.
struct PipelineContext {
    const WrinkleSynthInput& in;
    const WrinkleSynthOptions& opt;
    const ProgressCallback& progress;
    std::string what;     ///< for messages
    cv::Mat image;        ///< the photo, 8-bit BGR
    cv::Size size;
    bool camera = false;  ///< camera mapping (else UV)
    double mmPerUnit = 0, mpu = 0;
    RenderResult view;    ///< camera: the mesh as the camera sees it (outline, pitch, light, region frames)
};

/// What the light stage hands to synthesis.
struct PhotoLight {
    SynthOptions synth;   ///< opt.synth with the measured pitch
    cv::Mat photo;        ///< the photo the light, the synthesis and the depth scale see (removeSpecular: without highlights)
    cv::Mat smoothed;     ///< the photo the gradients come from (photoSmoothMm)
    cv::Mat specular;     ///< removeSpecular: the highlight share taken out per pixel (CV_32F), else empty
    cv::Mat gradient;     ///< its gradient
    /// What the depth-scale stage reads in place of photo, smoothed and specular: the removal with the
    /// local skin colour (WrinkleSynthOptions::depthSkinColourPx), or the same images when it matches.
    cv::Mat depthPhoto, depthSmoothed, depthSpecular;
    LightMode mode = LightMode::PerRegion;  ///< the mode used (falls back to Exemplar when no light is found)
    Light cameraLight;    ///< camera: the photo's light, camera frame
};

/// In order, as given or from the mesh's landmark vertices (projected, or through the UVs) or dlib (stage_landmarks.cpp).
FaceLandmarks findLandmarks(const PipelineContext& c);
/// Regions, wrinkle lines and neighbourhood (paper 3.2; stage_detect.cpp): res.detect, res.lineMask, secondsDetect.
/// `shading` (optional): the wrinkle-free face's shading under the photo's light (DetectOptions::shading).
void detectStage(const PipelineContext& c, const FaceLandmarks& lm, const cv::Mat& shading, WrinkleSynthResult& res);
/// The photo's highlights out and its light (stage_light.cpp), before detection: the photo, specular and
/// depth-stage images, mode and cameraLight of the result; res.light, res.highlights, secondsLight.
/// `features`: the landmarks' face and feature masks (empty without landmarks).
PhotoLight photoLightStage(const PipelineContext& c, const FeatureMasks& features, WrinkleSynthResult& res);
/// Camera with a light: the mesh's unwrinkled Lambertian shading a + (1 - a) max(n . l, 0.05) under
/// the photo's light, 0 off the mesh (DetectOptions::shading); else empty.
cv::Mat meshShading(const PipelineContext& c, const PhotoLight& light);
/// After detection: the skin pitch over the wrinkle neighbourhood and the band-limited photos and
/// gradients (stage_light.cpp): res.mmPerPixel, the rest of `light`, secondsLight.
void pitchStage(const PipelineContext& c, const cv::Mat& hood, WrinkleSynthResult& res, PhotoLight& light);
/// Per-region synthesis (paper 3.3, Eq. 1; stage_synthesis.cpp): res.heightMm, res.regions, relitSets, secondsSynth.
void synthesisStage(const PipelineContext& c, const cv::Mat& hood, const PhotoLight& light, WrinkleSynthResult& res);
/// The height's scale from the photo's shading, per detected region (stage_depth_scale.cpp): res.heightMm, res.heightScales.
void depthScaleStage(const PipelineContext& c, const cv::Mat& hood, const PhotoLight& light, WrinkleSynthResult& res);

}  // namespace wrinkle::detail
