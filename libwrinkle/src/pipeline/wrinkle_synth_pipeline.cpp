// runWrinkleSynth: the stages (detail_stages.hpp, one file each) in order, then displacement.
#include "wrinkle/pipeline/wrinkle_synth_pipeline.hpp"

#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "pipeline/detail_stages.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/render/renderer.hpp"

namespace wrinkle {

namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

}  // namespace

std::string toString(LightMode m) {
    switch (m) {
        case LightMode::Exemplar: return "exemplar";
        case LightMode::Global: return "global";
        case LightMode::PerRegion: return "per-region";
    }
    return "?";
}

LightMode parseLightMode(const std::string& t) {
    if (t == "exemplar") return LightMode::Exemplar;
    if (t == "global") return LightMode::Global;
    if (t == "per-region" || t == "region") return LightMode::PerRegion;
    throw InvalidInputError("light mode must be exemplar, global or per-region, got '" + t + "'");
}

std::string WrinkleSynthResult::report() const {
    std::ostringstream s;
    s.precision(3);
    s << "landmarks: " << detect.landmarks.report() << "\n";
    s << "detect: " << detect.report() << "\n";
    if (!highlights.empty()) s << "photo: " << highlights << "\n";
    if (!light.method.empty()) s << "light: " << light.report() << "\n";
    s << "synth: " << regions.size() << " region(s) or tile(s), " << relitSets << " relit exemplar set(s), pitch "
      << mmPerPixel << " mm/px, " << secondsSynth << " s\n";
    for (const auto& r : regions)
        s << "  region " << r.box.x << "," << r.box.y << "," << r.box.width << "," << r.box.height
          << (r.flattened ? " (tangent plane, foreshortening " : "") << (r.flattened ? std::to_string(r.foreshortening).substr(0, 4) + ")" : "")
          << ": " << r.report << "\n";
    for (const auto& h : heightScales)
        s << "  height from shading, region " << h.box.x << "," << h.box.y << "," << h.box.width << "," << h.box.height
          << ": " << h.scale.report() << "\n";
    s << displace.report() << "\n";
    s << "total " << seconds << " s (landmarks " << secondsLandmarks << ", detect " << secondsDetect << ", light "
      << secondsLight << ", synth " << secondsSynth << ", depth scale " << secondsDepthScale << ", displace " << secondsDisplace << ")";
    return s.str();
}

WrinkleSynthResult runWrinkleSynth(const WrinkleSynthInput& in, const WrinkleSynthOptions& opt,
                                   const ProgressCallback& progress) {
    const auto t0 = Clock::now();
    const std::string what = in.name.empty() ? std::string("wrinkle-synth") : in.name;
    if (in.image.empty()) throw InvalidInputError(what + ": empty image");
    in.mesh.validate(what + ": mesh");
    opt.displace.validate();
    opt.synth.validate();
    if (!std::isfinite(opt.photoSmoothMm) || opt.photoSmoothMm < 0 || opt.photoSmoothMm > 20)
        throw InvalidInputError("photo smoothing must be in [0, 20] mm, got " + std::to_string(opt.photoSmoothMm));
    if (!std::isfinite(opt.depthSkinColourPx) || opt.depthSkinColourPx < 0 || opt.depthSkinColourPx > 500)
        throw InvalidInputError("the depth stage's skin colour sigma must be in [0, 500] px, got " +
                                std::to_string(opt.depthSkinColourPx));
    if (!std::isfinite(opt.detectAlongMm) || opt.detectAlongMm < 0 || opt.detectAlongMm > 20)
        throw InvalidInputError("detection smoothing along the lines must be in [0, 20] mm, got " + std::to_string(opt.detectAlongMm));
    if (!std::isfinite(opt.photoAlongMm) || opt.photoAlongMm < 0 || opt.photoAlongMm > 20)
        throw InvalidInputError("photo smoothing along the lines must be in [0, 20] mm, got " + std::to_string(opt.photoAlongMm));
    in.exemplars.validate(what + ": exemplar set");
    cv::Mat image = in.image;
    if (image.type() == CV_8UC1) cv::cvtColor(image, image, cv::COLOR_GRAY2BGR);
    if (image.type() != CV_8UC3) throw InvalidInputError(what + ": image must be 8-bit grey or BGR");
    const cv::Size size = image.size();
    const bool camera = in.mapping.space == HeightSpace::Image;
    if (camera) {
        const auto& k = in.mapping.camera.intrinsics;
        if (k.width != size.width || k.height != size.height)
            throw InvalidInputError(what + ": image is " + std::to_string(size.width) + "x" + std::to_string(size.height) +
                                    " but the camera is " + std::to_string(k.width) + "x" + std::to_string(k.height));
    } else if (!in.mesh.hasUvs()) {
        throw InvalidInputError(what + ": the mesh has no UVs; texture-space (--uv) input needs them");
    }
    const double mmPerUnit = opt.displace.mmPerUnit > 0 ? opt.displace.mmPerUnit : millimetresPerUnit(in.mesh.units);
    const double mpu = mmPerUnit / 1000.0;
    WrinkleSynthResult res;
    detail::PipelineContext c{in, opt, progress, what, image, size, camera, mmPerUnit, mpu, {}};
    // landmarks
    reportProgress(progress, "landmarks", 0.0);
    auto t = Clock::now();
    const FaceLandmarks lm = detail::findLandmarks(c);
    res.secondsLandmarks = since(t);

    // the mesh as the camera sees it: outline exclusion, pitch, light and region frames
    if (camera) {
        RenderOptions ro;
        ro.metresPerUnit = mpu;
        ro.specular = 0;
        c.view = render(in.mesh, in.mapping.camera, ro);
    }

    // the photo's highlights and light, before detection: the mesh's own shading under that light tells
    // the face's shape from its wrinkles (DetectOptions::shading)
    reportProgress(progress, "light", 0.05);
    const FeatureMasks features = lm.found() ? buildFeatureMasks(lm, size, opt.detect.features) : FeatureMasks{};
    detail::PhotoLight light = detail::photoLightStage(c, features, res);
    const cv::Mat shading = opt.dropShadingEdges ? detail::meshShading(c, light) : cv::Mat();

    // detection (paper 3.2)
    reportProgress(progress, "detect", 0.1);
    detail::detectStage(c, lm, shading, res);
    const cv::Mat hood = res.detect.wrinkleMask.empty() ? cv::Mat::zeros(size, CV_8U) : res.detect.wrinkleMask;
    res.heightMm = cv::Mat::zeros(size, CV_32F);

    if (cv::countNonZero(hood) > 0) {
        reportProgress(progress, "light", 0.2);
        detail::pitchStage(c, hood, res, light);
        detail::synthesisStage(c, hood, light, res);   // paper 3.3, Eq. 1
        if (opt.heightFromShading) detail::depthScaleStage(c, hood, light, res);
    }

    // geometry (paper 3.3, last paragraph)
    reportProgress(progress, "displace", 0.85);
    t = Clock::now();
    DisplaceOptions dsp = opt.displace;
    dsp.mmPerUnit = mmPerUnit;
    res.displace = displaceWrinkles(in.mesh, res.heightMm, res.lineMask, in.mapping, dsp);
    res.secondsDisplace = since(t);
    res.seconds = since(t0);
    reportProgress(progress, "done", 1.0);
    return res;
}

}  // namespace wrinkle
