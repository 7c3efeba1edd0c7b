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

PhotoLight photoLightStage(const PipelineContext& c, const FeatureMasks& features, WrinkleSynthResult& res) {
    const WrinkleSynthOptions& opt = c.opt;
    const cv::Mat& image = c.image;
    const bool camera = c.camera;
    const RenderResult& view = c.view;
    PhotoLight out;
    auto t = PipelineClock::now();
    // the photo without its specular highlights over the face (removeSpecular): every later step assumes
    // Lambertian skin
    // (the depth-scale stage reads its own removal, with the local skin colour depthSkinColourPx: see
    // WrinkleSynthOptions; the light estimate and the synthesis read the one with opt.specular)
    cv::Mat photo = image, specular, depthPhoto, depthSpecular;
    if (camera && opt.removeSpecular) {
        cv::Mat skin = view.mask.clone();
        if (!features.face.empty()) skin &= features.face;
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
            if (!features.face.empty()) faceMask &= features.face;
            // skin only: eyes, brows, lips and nostrils have their own albedo
            if (!features.labels.empty()) faceMask &= (features.labels == 0);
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
    out.photo = photo;
    out.specular = specular;
    out.depthPhoto = depthPhoto.empty() ? photo : depthPhoto;
    out.depthSpecular = depthPhoto.empty() ? specular : depthSpecular;
    out.mode = mode;
    out.cameraLight = cameraLight;
    res.secondsLight += secondsSince(t);
    return out;
}

cv::Mat meshShading(const PipelineContext& c, const PhotoLight& light) {
    if (!c.camera || light.mode == LightMode::Exemplar || c.view.normals.empty()) return cv::Mat();
    const double a = std::clamp(light.cameraLight.ambient, 0.0, 0.95);
    const Eigen::Vector3d l = light.cameraLight.direction.normalized();
    cv::Mat s(c.size, CV_32F, cv::Scalar(0));
    for (int y = 0; y < s.rows; ++y)
        for (int x = 0; x < s.cols; ++x) {
            const cv::Vec3f nv = c.view.normals.at<cv::Vec3f>(y, x);
            const Eigen::Vector3d n(nv[0], nv[1], nv[2]);
            if (c.view.mask.at<uchar>(y, x) && n.norm() > 0.5)
                s.at<float>(y, x) = float(a + (1.0 - a) * std::max(0.05, n.normalized().dot(l)));
        }
    return s;
}

void pitchStage(const PipelineContext& c, const cv::Mat& hood, WrinkleSynthResult& res, PhotoLight& out) {
    const WrinkleSynthInput& in = c.in;
    const WrinkleSynthOptions& opt = c.opt;
    const cv::Size size = c.size;
    const bool camera = c.camera;
    const double mmPerUnit = c.mmPerUnit;
    const RenderResult& view = c.view;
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
    const cv::Mat smoothed = bandLimit(out.photo);
    const cv::Mat gradient = gradientFromImage(smoothed);
    out.depthSmoothed = out.depthPhoto.data == out.photo.data ? smoothed : bandLimit(out.depthPhoto);
    res.secondsLight += secondsSince(t);
    out.synth = sopt;
    out.smoothed = smoothed;
    out.gradient = gradient;
}

}  // namespace wrinkle::detail
