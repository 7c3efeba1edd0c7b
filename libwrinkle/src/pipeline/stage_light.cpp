// Stage: the photo's pitch on the skin and its light.
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "pipeline/detail_stages.hpp"
#include "synth/detail_specular.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/exemplar/height_bake.hpp"
#include "wrinkle/geometry/uv_raster.hpp"
#include "wrinkle/detect/edge_points.hpp"
#include "wrinkle/synth/gradient.hpp"
#include "wrinkle/synth/line_directions.hpp"
#include "wrinkle/synth/specular.hpp"

namespace wrinkle::detail {

namespace {
double median(std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
}
}  // namespace

PhotoLight lightStage(const PipelineContext& c, const cv::Mat& hood, WrinkleSynthResult& res) {
    const WrinkleSynthInput& in = c.in;
    const WrinkleSynthOptions& opt = c.opt;
    const cv::Mat& image = c.image;
    const cv::Size size = c.size;
    const bool camera = c.camera;
    const double mmPerUnit = c.mmPerUnit;
    const RenderResult& view = c.view;
    PhotoLight out;
    auto t = PipelineClock::now();
    std::vector<double> pitches;
    if (camera) {
        const double f = std::sqrt(in.mapping.camera.intrinsics.fx * in.mapping.camera.intrinsics.fy);
        for (int y = 0; y < size.height; ++y)
            for (int x = 0; x < size.width; ++x)
                if (hood.at<uchar>(y, x) && view.depth.at<float>(y, x) > 0)
                    pitches.push_back(1000.0 * view.depth.at<float>(y, x) / f);
    } else {
        const UvRaster raster = rasterizeUv(in.mesh, size.width, size.height);
        const TexelPitch tp = texelPitch(in.mesh, raster, mmPerUnit);
        for (int y = 0; y < size.height; ++y)
            for (int x = 0; x < size.width; ++x) {
                if (!hood.at<uchar>(y, x)) continue;
                const double a = tp.alongX.at<float>(y, x), b = tp.alongY.at<float>(y, x);
                if (std::isfinite(a) && std::isfinite(b) && a > 0 && b > 0) pitches.push_back(std::sqrt(a * b));
            }
    }
    res.mmPerPixel = median(pitches);
    SynthOptions sopt = opt.synth;
    if (sopt.inputMmPerPixel <= 0 && res.mmPerPixel > 0) sopt.inputMmPerPixel = res.mmPerPixel;

    // the photo without its specular highlights over the face (removeSpecular): every later step assumes
    // Lambertian skin
    // (the depth-scale stage reads its own removal, with the local skin colour depthSkinColourPx: see
    // WrinkleSynthOptions; the light estimate and the synthesis read the one with opt.specular)
    cv::Mat photo = image, specular, depthPhoto, depthSpecular;
    if (camera && opt.removeSpecular) {
        cv::Mat skin = view.mask.clone();
        if (!res.detect.features.face.empty()) skin &= res.detect.features.face;
        if (cv::countNonZero(skin) >= 64) {
            // (one global pass for both removals: they differ only in the local skin colour)
            const detail::SpecularPass first = detail::specularFirstPass(image, skin, opt.specular);
            const DiffuseImage d = detail::specularFinish(first, image, skin, opt.specular);
            photo = d.bgr;
            specular = d.specular;
            res.highlights = d.report();
            if (opt.depthSkinColourPx != opt.specular.localSkinPx && opt.heightFromShading) {
                SpecularOptions so = opt.specular;
                so.localSkinPx = opt.depthSkinColourPx;
                const DiffuseImage dd = detail::specularFinish(first, image, skin, so);
                depthPhoto = dd.bgr;
                depthSpecular = dd.specular;
            }
        }
    }
    // band-limited photo for the gradients (photoSmoothMm); the light estimate keeps the photo as it is
    // (a fresh buffer: `image` shares the caller's pixels, which must stay as they are)
    auto bandLimit = [&](const cv::Mat& ph) {
        cv::Mat smoothed;
        const double sigma = opt.photoSmoothMm > 0 && res.mmPerPixel > 0 ? opt.photoSmoothMm / res.mmPerPixel : 0.0;
        if (sigma >= 0.2) cv::GaussianBlur(ph, smoothed, cv::Size(), sigma, sigma, cv::BORDER_REPLICATE);
        else smoothed = ph;
        // ... and along its lines (photoAlongMm): noise and stubble out, the furrows' profiles kept
        // (over the wrinkle neighbourhood's box with room for every reader's filters: the synthesis, the
        // tangent-plane warps, the shading fit's high-pass; a fresh buffer, `smoothed` may share the caller's pixels)
        const double along = opt.photoAlongMm > 0 && res.mmPerPixel > 0 ? opt.photoAlongMm / res.mmPerPixel : 0.0;
        if (along >= 0.3 && cv::countNonZero(hood) > 0) {
            const int grow = int(std::ceil(3.0 * along + 3.0 * opt.shadingFitOptions.highPassMm / res.mmPerPixel)) +
                             opt.tileMarginPx + opt.displace.neighbourhoodPx + 8;
            const cv::Rect b = cv::boundingRect(hood);
            const cv::Rect r = cv::Rect(b.x - grow, b.y - grow, b.width + 2 * grow, b.height + 2 * grow) & cv::Rect(0, 0, size.width, size.height);
            smoothed = smoothed.clone();
            const cv::Mat part = smoothed(r);
            smoothAlongLines(part, lineDirections(luminance(part), 0.5 * along, along), along).copyTo(part);
        }
        return smoothed;
    };
    const cv::Mat smoothed = bandLimit(photo);
    const cv::Mat gradient = gradientFromImage(smoothed);
    LightMode mode = opt.light;
    if (mode == LightMode::PerRegion && !camera) mode = LightMode::Global;
    Light cameraLight;
    if (mode != LightMode::Exemplar) {
        if (camera && opt.knownLight) {
            res.light = LightEstimate{};
            res.light.light = opt.cameraLight;
            res.light.method = "given";
            cameraLight = opt.cameraLight;
        } else if (camera) {
            cv::Mat faceMask = view.mask.clone();
            if (!res.detect.features.face.empty()) faceMask &= res.detect.features.face;
            // skin only: eyes, brows, lips and nostrils have their own albedo
            if (!res.detect.features.labels.empty()) faceMask &= (res.detect.features.labels == 0);
            if (cv::countNonZero(faceMask) < 64) faceMask = view.mask;
            try {
                res.light = estimateLightFromNormals(view.normals, photo, faceMask);
                cameraLight = res.light.light;
            } catch (const InvalidInputError& e) {
                // shading does not follow the mesh (e.g. a poorly fitting mesh): keep the exemplars' light
                res.light = LightEstimate{};
                res.light.method = std::string("none (") + e.what() + "; exemplar light used)";
                mode = LightMode::Exemplar;
            }
        }
        // UV space: the synth module estimates the light from the gradients itself
    }
    out.specular = specular;
    if (depthPhoto.empty()) {
        out.depthPhoto = photo;
        out.depthSmoothed = smoothed;
        out.depthSpecular = specular;
    } else {
        out.depthPhoto = depthPhoto;
        out.depthSmoothed = bandLimit(depthPhoto);
        out.depthSpecular = depthSpecular;
    }
    res.secondsLight = secondsSince(t);
    out.synth = sopt;
    out.photo = photo;
    out.smoothed = smoothed;
    out.gradient = gradient;
    out.mode = mode;
    out.cameraLight = cameraLight;
    return out;
}

}  // namespace wrinkle::detail
