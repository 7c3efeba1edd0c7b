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
void detectStage(const PipelineContext& c, const FaceLandmarks& lm, WrinkleSynthResult& res);
/// Skin pitch and the photo's light (stage_light.cpp): res.mmPerPixel, res.light, secondsLight.
PhotoLight lightStage(const PipelineContext& c, const cv::Mat& hood, WrinkleSynthResult& res);
/// Per-region synthesis (paper 3.3, Eq. 1; stage_synthesis.cpp): res.heightMm, res.regions, relitSets, secondsSynth.
void synthesisStage(const PipelineContext& c, const cv::Mat& hood, const PhotoLight& light, WrinkleSynthResult& res);
/// The height's scale from the photo's shading, per detected region (stage_depth_scale.cpp): res.heightMm, res.heightScales.
void depthScaleStage(const PipelineContext& c, const cv::Mat& hood, const PhotoLight& light, WrinkleSynthResult& res);

}  // namespace wrinkle::detail
