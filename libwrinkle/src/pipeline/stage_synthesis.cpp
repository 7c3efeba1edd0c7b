// Stage: per-region synthesis (paper 3.3, Eq. 1): each region (or tile) relit with its own
// light and synthesized on its tangent plane; heights blended over the tiles' margins.
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <tuple>

#include "pipeline/detail_stages.hpp"
#include "wrinkle/detect/edge_points.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/synth/gradient.hpp"

namespace wrinkle::detail {

namespace {
/// Surface frame of a region as seen from the camera: x, y = image axes projected on the
/// tangent plane, z = mean normal toward the camera (the synth module's frame).
Eigen::Matrix3d regionFrame(const Eigen::Vector3d& meanNormal) {
    Eigen::Vector3d n = meanNormal.normalized();
    if (!n.allFinite()) n = Eigen::Vector3d(0, 0, -1);
    Eigen::Vector3d ex = Eigen::Vector3d::UnitX() - n.x() * n;
    if (ex.norm() < 1e-6) ex = Eigen::Vector3d::UnitY() - n.y() * n;
    ex.normalize();
    Eigen::Vector3d ey = Eigen::Vector3d::UnitY() - n.y() * n - ex.y() * ex;
    ey.normalize();
    Eigen::Matrix3d F;
    F.row(0) = ex.transpose();
    F.row(1) = ey.transpose();
    F.row(2) = n.transpose();
    return F;
}

Light toRegionLight(const Light& cameraLight, const Eigen::Matrix3d& frame) {
    Light l = cameraLight;
    l.direction = (frame * cameraLight.direction).normalized();
    if (l.direction.z() < 0.05) {  // light behind the region's surface: keep it just above the horizon
        l.direction.z() = 0.05;
        l.direction.normalize();
    }
    return l;
}

/// Affine map from photo pixels to a region's tangent plane, sampled at `pitchMm` per
/// pixel: the perspective ray-plane map linearized at the region's centre.
struct TangentWarp {
    cv::Mat toFlat;                  ///< 2x3, photo px -> flat px
    cv::Size size;                   ///< flat canvas covering the region's box
    double foreshortening = 1.0;     ///< singular value ratio of the px -> mm Jacobian
    bool ok = false;
};

TangentWarp tangentWarp(const Intrinsics& K, const Eigen::Vector3d& centreMm, const Eigen::Matrix3d& frame,
                        const cv::Rect& box, double pitchMm) {
    TangentWarp w;
    const Eigen::Vector3d n = frame.row(2).transpose();
    const double u0 = K.fx * centreMm.x() / centreMm.z() + K.cx, v0 = K.fy * centreMm.y() / centreMm.z() + K.cy;
    bool finite = true;
    auto onPlane = [&](double u, double v) {  // tangent coordinates (mm) of the ray through (u, v)
        const Eigen::Vector3d d((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);
        const double nd = n.dot(d);
        if (std::abs(nd) < 1e-6) finite = false;
        const Eigen::Vector3d X = (n.dot(centreMm) / nd) * d - centreMm;
        return Eigen::Vector2d(frame.row(0).dot(X), frame.row(1).dot(X));
    };
    Eigen::Matrix2d J;
    J.col(0) = 0.5 * (onPlane(u0 + 1, v0) - onPlane(u0 - 1, v0));
    J.col(1) = 0.5 * (onPlane(u0, v0 + 1) - onPlane(u0, v0 - 1));
    if (!finite || !J.allFinite() || !(pitchMm > 0)) return w;
    const Eigen::Vector2d sv = Eigen::JacobiSVD<Eigen::Matrix2d>(J).singularValues();
    if (!(sv(1) > 1e-9)) return w;
    w.foreshortening = sv(0) / sv(1);
    const Eigen::Matrix2d A = J / pitchMm;
    Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
    for (int x : {box.x, box.x + box.width})
        for (int y : {box.y, box.y + box.height}) {
            const Eigen::Vector2d q = A * Eigen::Vector2d(x - u0, y - v0);
            lo = lo.cwiseMin(q);
            hi = hi.cwiseMax(q);
        }
    w.size = cv::Size(int(std::ceil(hi.x() - lo.x())) + 2, int(std::ceil(hi.y() - lo.y())) + 2);
    const Eigen::Vector2d t = -A * Eigen::Vector2d(u0, v0) - lo + Eigen::Vector2d(1, 1);
    w.toFlat = (cv::Mat_<double>(2, 3) << A(0, 0), A(0, 1), t.x(), A(1, 0), A(1, 1), t.y());
    w.ok = double(w.size.area()) <= 16.0 * std::max(1, box.area());
    return w;
}

}  // namespace

void synthesisStage(const PipelineContext& c, const cv::Mat& hood, const PhotoLight& light, WrinkleSynthResult& res) {
    const WrinkleSynthInput& in = c.in;
    const WrinkleSynthOptions& opt = c.opt;
    const ProgressCallback& progress = c.progress;
    const cv::Size size = c.size;
    const bool camera = c.camera;
    const RenderResult& view = c.view;
    const SynthOptions& sopt = light.synth;
    const cv::Mat& smoothed = light.smoothed;
    const cv::Mat& gradient = light.gradient;
    const LightMode mode = light.mode;
    const Light& cameraLight = light.cameraLight;
    auto t = PipelineClock::now();
    struct Job {
        cv::Rect box;      // pixels this job writes
        Light light;
        bool relit;
        TangentWarp flat;  // ok: synthesize on the region's tangent plane
        cv::Rect context;  // pixels it synthesizes (box + margin for tiles)
    };
    std::vector<Job> jobs;
    const cv::Rect whole(0, 0, size.width, size.height);
    const Eigen::Matrix3d frontal = regionFrame(Eigen::Vector3d(0, 0, -1));
    if (mode == LightMode::PerRegion) {
        const int grow = opt.displace.neighbourhoodPx + 2;
        const auto& K = in.mapping.camera.intrinsics;
        std::vector<std::pair<cv::Rect, cv::Rect>> tiles;  // (box, context)
        for (const auto& g : res.detect.regions) {
            const cv::Rect region = cv::Rect(g.box.x - grow, g.box.y - grow, g.box.width + 2 * grow, g.box.height + 2 * grow) & whole;
            // large regions: tiles with their own frame (the light turns with the skin across a forehead)
            const int nx = opt.tilePx > 0 ? std::max(1, int(std::lround(double(region.width) / opt.tilePx))) : 1;
            const int ny = opt.tilePx > 0 ? std::max(1, int(std::lround(double(region.height) / opt.tilePx))) : 1;
            for (int ty = 0; ty < ny; ++ty)
                for (int tx = 0; tx < nx; ++tx) {
                    const int x0 = region.x + region.width * tx / nx, x1 = region.x + region.width * (tx + 1) / nx;
                    const int y0 = region.y + region.height * ty / ny, y1 = region.y + region.height * (ty + 1) / ny;
                    const cv::Rect b(x0, y0, x1 - x0, y1 - y0);
                    const int mg = nx * ny > 1 ? opt.tileMarginPx : 0;
                    tiles.emplace_back(b, cv::Rect(b.x - mg, b.y - mg, b.width + 2 * mg, b.height + 2 * mg) & whole);
                }
        }
        for (const auto& [box, context] : tiles) {
            // mean normal and surface point of the region's wrinkle pixels (all its pixels when it has none)
            Eigen::Vector3d n = Eigen::Vector3d::Zero(), centre = Eigen::Vector3d::Zero();
            int count = 0;
            for (int pass = 0; pass < 2 && count == 0; ++pass)
                for (int y = box.y; y < box.y + box.height; ++y)
                    for (int x = box.x; x < box.x + box.width; ++x) {
                        const float z = view.depth.at<float>(y, x);
                        if (!(z > 0) || (pass == 0 && !hood.at<uchar>(y, x))) continue;
                        const cv::Vec3f v = view.normals.at<cv::Vec3f>(y, x);
                        n += Eigen::Vector3d(v[0], v[1], v[2]);
                        centre += K.unproject(x, y, 1000.0 * z);
                        ++count;
                    }
            const Eigen::Matrix3d F = n.norm() > 0 ? regionFrame(n) : frontal;
            TangentWarp flat;
            if (opt.flattenRegions && count > 0 && res.mmPerPixel > 0)
                flat = tangentWarp(K, centre / count, F, context, res.mmPerPixel);
            jobs.push_back({box, toRegionLight(cameraLight, F), true, flat, context});
        }
    } else {
        Light l = res.light.light;
        if (camera && mode == LightMode::Global) l = toRegionLight(cameraLight, frontal);
        if (mode == LightMode::Exemplar) l = Light{};
        const cv::Rect all = cv::boundingRect(hood);
        jobs.push_back({all, l, mode != LightMode::Exemplar, TangentWarp{}, all});
    }
    // one relit synthesizer for all regions: a new light re-forms its relit gradients (a pass
    // over the texels); regions with nearly the same light (lightBinDeg bins) share the bin's light
    std::map<std::tuple<int, int, int>, Light> binLights;
    std::unique_ptr<Synthesizer> plain, relitSyn;
    cv::Mat assigned = cv::Mat::zeros(size, CV_8U);
    // heights blended where tiles' margins overlap: weight 1 in a job's box, falling
    // linearly over its margin, so a furrow crossing a tile border has no step
    cv::Mat heightSum = cv::Mat::zeros(size, CV_32F), weightSum = cv::Mat::zeros(size, CV_32F);
    cv::Mat lum;  // luminance of the photo, for flattened regions
    std::string report;
    for (size_t i = 0; i < jobs.size(); ++i) {
        const auto& j = jobs[i];
        if (j.box.empty()) continue;
        cv::Mat m = hood(j.box) & ~assigned(j.box);
        if (cv::countNonZero(m) == 0) continue;
        assigned(j.box) |= m;
        Synthesizer* syn = nullptr;
        const Light* jobLight = nullptr;  // relit with a camera: the light of the job's bin
        SynthOptions so = sopt;
        if (!j.relit) {
            so.exemplarGradients = ExemplarGradients::Texture;  // the exemplars' own (texture) gradients
            if (!plain) plain = std::make_unique<Synthesizer>(in.exemplars, so);
            syn = plain.get();
        } else {
            so.exemplarGradients = ExemplarGradients::Relit;
            so.hasLight = false;  // camera: the bin's light per run; UV: estimated from the gradients
            so.cacheKnn = false;
            so.enrichmentK = opt.relitEnrichmentK;
            // bins of the direction's tangential part (about lightBinDeg of arc): lights near the
            // normal share a set whatever their azimuth
            const double q = std::max(1e-3, opt.lightBinDeg * M_PI / 180.0);
            const auto key = std::make_tuple(int(std::lround(j.light.direction.x() / q)),
                                             int(std::lround(j.light.direction.y() / q)),
                                             int(std::lround(j.light.ambient * 20)));
            const Light& binLight = binLights.emplace(key, j.light).first->second;
            if (camera) jobLight = &binLight;
            if (!relitSyn) relitSyn = std::make_unique<Synthesizer>(in.exemplars, so);
            syn = relitSyn.get();
        }
        reportProgress(progress, "synthesize", 0.3 + 0.5 * double(i) / double(jobs.size()));
        const auto tr = PipelineClock::now();
        // per EM step, so a callback that cancels (Ctrl-C) stops within one step
        ProgressCallback sub;
        if (progress)
            sub = [&](const std::string&, double f) {
                reportProgress(progress, "synthesize", 0.3 + 0.5 * (double(i) + f) / double(jobs.size()));
            };
        // synthesized: the job's wrinkle pixels and, for tiles, the neighbourhood's pixels in the margin
        cv::Mat ctx = hood(j.context).clone();
        ctx(j.box - j.context.tl()).setTo(0);
        ctx(j.box - j.context.tl()) |= m;
        cv::Mat h;  // height over the context
        if (j.flat.ok) {
            // photo and mask onto the tangent plane, synthesis there, height back (bilinear)
            if (lum.empty()) lum = luminance(smoothed);
            cv::Mat full = cv::Mat::zeros(size, CV_8U), flatLum, flatMask;
            ctx.copyTo(full(j.context));
            cv::warpAffine(lum, flatLum, j.flat.toFlat, j.flat.size, cv::INTER_CUBIC, cv::BORDER_REPLICATE);
            cv::warpAffine(full, flatMask, j.flat.toFlat, j.flat.size, cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
            cv::dilate(flatMask, flatMask, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5)));
            const cv::Mat flatGradient = gradientFromImage(flatLum);
            const SynthResult sr = jobLight ? syn->run(flatGradient, flatMask, *jobLight, sub)
                                            : syn->run(flatGradient, flatMask, sub);
            cv::Mat back;
            cv::warpAffine(sr.height, back, j.flat.toFlat, size, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                           cv::BORDER_CONSTANT, 0);
            h = back(j.context);
            report = sr.report();
        } else {
            const cv::Mat g = gradient(j.context).clone();
            const SynthResult sr = jobLight ? syn->run(g, ctx, *jobLight, sub) : syn->run(g, ctx, sub);
            h = sr.height;
            report = sr.report();
        }
        const double ramp = double(std::max(0, opt.tileMarginPx)) + 1.0;
        for (int y = 0; y < j.context.height; ++y)
            for (int x = 0; x < j.context.width; ++x) {
                if (!ctx.at<uchar>(y, x)) continue;
                const int X = j.context.x + x, Y = j.context.y + y;
                const int dx = std::max({0, j.box.x - X, X - (j.box.x + j.box.width - 1)});
                const int dy = std::max({0, j.box.y - Y, Y - (j.box.y + j.box.height - 1)});
                const float w = float(std::max(0.0, 1.0 - std::max(dx, dy) / ramp));
                heightSum.at<float>(Y, X) += w * h.at<float>(y, x);
                weightSum.at<float>(Y, X) += w;
            }
        RegionSynthesis rs;
        rs.box = j.box;
        rs.light = j.light;
        rs.relit = j.relit;
        rs.flattened = j.flat.ok;
        rs.foreshortening = j.flat.foreshortening;
        rs.seconds = secondsSince(tr);
        rs.report = report;
        res.regions.push_back(rs);
    }
    res.relitSets = int(binLights.size());
    cv::Mat covered = weightSum > 0;
    cv::divide(heightSum, cv::max(weightSum, 1e-6f), res.heightMm);
    res.heightMm.setTo(0, ~covered);
    res.heightMm.setTo(0, hood == 0);
    res.secondsSynth = secondsSince(t);
}

}  // namespace wrinkle::detail
