#include "wrinkle/exemplar/exemplar_extract.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "wrinkle/error.hpp"
#include "wrinkle/geometry/laplacian_smoothing.hpp"
#include "wrinkle/io/atomic_file.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/synth/gradient.hpp"

namespace wrinkle {

std::string toString(SmoothRoute route) {
    switch (route) {
        case SmoothRoute::DisplacementMap: return "displacement-map";
        case SmoothRoute::Given: return "given-smooth";
        case SmoothRoute::Registered: return "registered-neutral";
        case SmoothRoute::Laplacian: return "laplacian-smoothed";
    }
    return "unknown";
}

std::string ExemplarExtractResult::report() const {
    std::ostringstream s;
    s << "exemplar extraction (" << toString(route) << "): " << set.size() << " exemplars from " << cropsPx.size()
      << " crop(s), UV height in [" << heightMinMm << ", " << heightMaxMm << "] mm (rms " << heightRmsMm << "), "
      << seconds << " s";
    return s.str();
}

namespace {
double meanEdgeLength(const FaceMesh& m) {
    double s = 0;
    for (int f = 0; f < m.numTriangles(); ++f)
        for (int k = 0; k < 3; ++k) s += (m.vertices.row(m.triangles(f, k)) - m.vertices.row(m.triangles(f, (k + 1) % 3))).norm();
    return s / (3.0 * std::max(1, m.numTriangles()));
}

nlohmann::json planeStats(const cv::Mat& h, const cv::Mat& mask) {
    double mn = 1e300, mx = -1e300, sum = 0, ss = 0;
    int n = 0;
    for (int y = 0; y < h.rows; ++y)
        for (int x = 0; x < h.cols; ++x)
            if (mask.at<uchar>(y, x)) {
                const double v = h.at<float>(y, x);
                mn = std::min(mn, v);
                mx = std::max(mx, v);
                sum += v;
                ss += v * v;
                ++n;
            }
    nlohmann::json j;
    j["validFraction"] = h.total() ? static_cast<double>(n) / h.total() : 0.0;
    if (n) {
        const double mean = sum / n;
        j["hMinMm"] = mn;
        j["hMaxMm"] = mx;
        j["hMeanMm"] = mean;
        j["hStdMm"] = std::sqrt(std::max(0.0, ss / n - mean * mean));
    }
    return j;
}
}  // namespace

ExemplarExtractResult extractExemplars(const ExemplarSource& src, const ExemplarExtractOptions& opt,
                                       const ProgressCallback& progress) {
    const auto t0 = std::chrono::steady_clock::now();
    src.detail.validate("exemplar mesh");
    if (!src.detail.hasUvs()) throw InvalidInputError("exemplar mesh: no texture coordinates (UVs are required)");
    if (src.texture.empty()) throw InvalidInputError("exemplar texture: empty image");
    if (opt.resolution < 16 || opt.resolution > kMaxImageSide)
        throw InvalidInputError("exemplar extraction: resolution must be in 16.." + std::to_string(kMaxImageSide));
    if (opt.rotationsDeg.empty()) throw InvalidInputError("exemplar extraction: no rotations given");
    ExemplarExtractResult res;
    res.mmPerUnit = opt.mmPerUnit > 0 ? opt.mmPerUnit : millimetresPerUnit(src.detail.units);
    const int W = opt.resolution, H = opt.resolution;

    // 1) Height in UV space.
    cv::Mat heightMm, hMask;
    UvRaster raster;
    if (!src.displacement.empty()) {
        res.route = SmoothRoute::DisplacementMap;
        reportProgress(progress, "rasterize UVs", 0.0);
        UvRasterOptions ro;
        ro.threads = opt.threads;
        raster = rasterizeUv(src.detail, W, H, ro);
        reportProgress(progress, "displacement map", 0.3);
        const TexelPitch pitch = texelPitch(src.detail, raster, res.mmPerUnit);
        DisplacementMapOptions dopt = opt.displacement;
        if (!(dopt.scaleMm > 0)) {
            if (src.normalMap.empty())
                throw InvalidInputError("displacement map: no scale given and no normal map to fit it from");
            // Fit at the normal map's own resolution, over the whole UV layout.
            const int nw = src.normalMap.cols, nh = src.normalMap.rows;
            const UvRaster rn = rasterizeUv(src.detail, nw, nh);
            res.scaleFit = estimateDisplacementScale(src.displacement, src.normalMap, rn,
                                                     texelPitch(src.detail, rn, res.mmPerUnit),
                                                     dopt.highPassMm > 0 ? dopt.highPassMm : 3.0);
            if (!(res.scaleFit.scaleMm > 0))
                throw InvalidInputError("displacement map: the scale fitted from the normal map is not positive (" +
                                        res.scaleFit.report() + ")");
            dopt.scaleMm = res.scaleFit.scaleMm;
        }
        const DisplacementHeight dh = heightFromDisplacementMap(src.displacement, raster, pitch, dopt);
        heightMm = dh.heightMm;
        hMask = dh.mask;
    } else {
        FaceMesh smooth;
        if (src.smooth.numVertices() > 0) {
            res.route = SmoothRoute::Given;
            smooth = src.smooth;
        } else if (src.neutral.numVertices() > 0) {
            res.route = SmoothRoute::Registered;
            NonrigidRegistrationOptions ro = opt.registration;
            ro.sharedConnectivity = src.neutral.numVertices() == src.detail.numVertices();
            res.registration = registerNonrigid(src.neutral, src.detail, ro, {}, [&](const std::string& s, double f) {
                reportProgress(progress, s, 0.4 * f);
            });
            smooth = src.neutral;
            smooth.vertices = res.registration.vertices;
            smooth.normals.resize(0, 3);
        } else {
            res.route = SmoothRoute::Laplacian;
            if (!(opt.smoothScaleMm > 0)) throw InvalidInputError("exemplar extraction: smoothScaleMm must be positive");
            LaplacianSmoothOptions lo;
            lo.step = 0.5;
            const double edgeMm = meanEdgeLength(src.detail) * res.mmPerUnit;
            const double ratio = opt.smoothScaleMm / std::max(1e-12, edgeMm);
            lo.iterations = std::clamp(static_cast<int>(std::ceil(ratio * ratio / lo.step)), 1, 5000);
            reportProgress(progress, "laplacian smoothing", 0.1);
            smooth = src.detail;
            smooth.vertices = smoothPositions(src.detail.vertices, src.detail.triangles, lo);
            smooth.normals.resize(0, 3);
        }
        res.smoothUsed = smooth;
        HeightBakeOptions bo;
        bo.width = W;
        bo.height = H;
        bo.mmPerUnit = res.mmPerUnit;
        bo.threads = opt.threads;
        HeightBakeResult hb = bakeHeight(src.detail, smooth, bo, [&](const std::string& s, double f) {
            reportProgress(progress, s, 0.4 + 0.4 * f);
        });
        heightMm = hb.heightMm;
        hMask = hb.mask;
        raster = std::move(hb.raster);
    }
    const TexelPitch pitch = texelPitch(src.detail, raster, res.mmPerUnit);

    // 2) Texture and its gradient in the same UV grid; texels next to invalid ones are invalid
    //    (the Sobel footprint would straddle a UV seam).
    reportProgress(progress, "texture gradient", 0.8);
    cv::Mat tex;
    cv::resize(src.texture, tex, cv::Size(W, H), 0, 0, src.texture.cols > W ? cv::INTER_AREA : cv::INTER_LINEAR);
    if (tex.channels() == 1) cv::cvtColor(tex, tex, cv::COLOR_GRAY2BGR);
    if (tex.channels() == 4) cv::cvtColor(tex, tex, cv::COLOR_BGRA2BGR);
    if (tex.depth() != CV_8U) tex.convertTo(tex, CV_8U, tex.depth() == CV_16U ? 1.0 / 257.0 : 255.0);
    const cv::Mat g = gradientFromImage(tex);
    cv::Mat mask;
    cv::erode(hMask, mask, cv::Mat(), cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
    res.uv.mask = mask;
    res.uv.h = heightMm.clone();
    res.uv.h.setTo(0.0f, mask == 0);
    cv::patchNaNs(res.uv.h, 0.0);
    cv::extractChannel(g, res.uv.gx, 0);
    cv::extractChannel(g, res.uv.gy, 1);
    res.uv.gx.setTo(0.0f, mask == 0);
    res.uv.gy.setTo(0.0f, mask == 0);
    res.uv.texture = tex;
    const nlohmann::json all = planeStats(res.uv.h, mask);
    res.heightMinMm = all.value("hMinMm", 0.0);
    res.heightMaxMm = all.value("hMaxMm", 0.0);
    res.heightRmsMm = std::sqrt(std::pow(all.value("hStdMm", 0.0), 2) + std::pow(all.value("hMeanMm", 0.0), 2));

    // 3) Crops.
    std::vector<ExemplarCrop> crops = opt.crops;
    if (crops.empty()) {
        ExemplarCrop c;
        c.name = "forehead";
        const double p = pitch.medianIsotropic();
        if (src.landmarks.size() >= 27) {
            c.rect = foreheadCropFromLandmarks(src.detail, src.landmarks, W, H, pitch.medianXY().y(), opt.autoCropHeightMm);
        } else {
            const cv::Size sz(std::max(8, static_cast<int>(std::lround(opt.autoCropWidthMm / p))),
                              std::max(8, static_cast<int>(std::lround(opt.autoCropHeightMm / p))));
            c.rect = findWrinkleCrop(res.uv.h, mask, sz);
            c.name = "auto";
        }
        if (c.rect.area() <= 0) throw InvalidInputError("exemplar extraction: no automatic crop found; give --crop");
        crops.push_back(c);
    }
    for (auto& c : crops) {
        if (c.inUv) {
            const cv::Rect2d uv = c.rect;
            c.rect = cv::Rect2d(uv.x * W, (1.0 - (uv.y + uv.height)) * H, uv.width * W, uv.height * H);
            c.inUv = false;
        }
        const cv::Rect2d clipped = c.rect & cv::Rect2d(0, 0, W, H);
        if (!(clipped.width >= 4 && clipped.height >= 4))
            throw InvalidInputError("exemplar crop '" + c.name + "': rectangle is empty or outside the " + std::to_string(W) +
                                    "x" + std::to_string(H) + " UV image");
        c.rect = clipped;
    }
    res.cropsPx = crops;

    // 4) Rotations.
    reportProgress(progress, "crop and rotate", 0.9);
    res.set.lambdaHint = opt.lambdaHint;
    for (const auto& c : crops) {
        const cv::Rect ir(cv::Point(static_cast<int>(c.rect.x), static_cast<int>(c.rect.y)),
                          cv::Size(static_cast<int>(c.rect.width), static_cast<int>(c.rect.height)));
        const Eigen::Vector2d pxy = pitch.medianXY(ir);
        if (!(pxy.x() > 0 && pxy.y() > 0))
            throw InvalidInputError("exemplar crop '" + c.name + "': no valid texels inside it");
        for (double deg : opt.rotationsDeg) {
            CropTransform tf;
            tf.rotationDeg = deg;
            tf.sourcePitchMm = pxy;
            tf.targetMmPerPixel = opt.targetMmPerPixel;
            ExemplarPlanes p = cropAndRotate(res.uv, c.rect, tf);
            Exemplar e;
            char name[96];
            std::snprintf(name, sizeof name, "%s_r%03d", c.name.c_str(), static_cast<int>(std::lround(deg)));
            e.name = name;
            e.h = p.h;
            e.gx = p.gx;
            e.gy = p.gy;
            e.mask = p.mask;
            e.mmPerPixel = opt.targetMmPerPixel > 0 ? opt.targetMmPerPixel : std::sqrt(pxy.x() * pxy.y());
            e.rotationDeg = deg;
            e.meta = planeStats(p.h, p.mask);
            e.meta["crop"] = c.name;
            e.meta["cropRectPx"] = {c.rect.x, c.rect.y, c.rect.width, c.rect.height};
            e.meta["cropRectUv"] = {c.rect.x / W, 1.0 - (c.rect.y + c.rect.height) / H, c.rect.width / W, c.rect.height / H};
            e.meta["uvResolution"] = W;
            e.meta["sourcePitchMm"] = {pxy.x(), pxy.y()};
            e.meta["heightUnits"] = "mm";
            e.meta["gradientUnits"] = "luminance per pixel (Sobel/8 of Y in [0,1])";
            if (cv::countNonZero(e.mask) == 0)
                throw InvalidInputError("exemplar crop '" + c.name + "': no valid texels after rotation");
            res.set.exemplars.push_back(std::move(e));
            res.textures.push_back(p.texture);
        }
    }
    res.set.gradientKind = GradientKind::Luminance;  // Sobel of the texture's luminance (manifest "gradientKind")
    nlohmann::json meta = src.provenance;
    meta["route"] = toString(res.route);
    meta["mmPerUnit"] = res.mmPerUnit;
    meta["uvResolution"] = W;
    meta["uvHeightStats"] = all;
    meta["units"] = {{"height", "mm"}, {"mmPerPixel", "mm of skin per exemplar pixel"}};
    if (res.route == SmoothRoute::DisplacementMap) {
        const bool fitted = !(opt.displacement.scaleMm > 0);
        meta["displacement"] = {{"scaleMmPerUnit", fitted ? res.scaleFit.scaleMm : opt.displacement.scaleMm},
                                {"scaleSource", fitted ? res.scaleFit.report() : "given"},
                                {"highPassMm", opt.displacement.highPassMm},
                                {"zeroLevel", opt.displacement.highPassMm > 0 ? "local Gaussian mean (high-pass)"
                                                                              : "median or given value"}};
    }
    if (res.route == SmoothRoute::Registered) meta["registration"] = res.registration.report();
    if (res.route == SmoothRoute::Laplacian) meta["smoothScaleMm"] = opt.smoothScaleMm;
    res.set.meta = meta;
    res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    reportProgress(progress, "crop and rotate", 1.0);
    return res;
}

cv::Mat renderExemplarPreview(const ExemplarExtractResult& r, int tileHeight) {
    if (r.set.empty()) throw InvalidInputError("exemplar preview: the set is empty");
    // One symmetric colour range for all tiles: the 99th percentile of |h| over valid texels.
    std::vector<float> mags;
    for (const auto& e : r.set.exemplars)
        for (int y = 0; y < e.h.rows; ++y)
            for (int x = 0; x < e.h.cols; ++x)
                if (e.mask.empty() || e.mask.at<uchar>(y, x)) mags.push_back(std::abs(e.h.at<float>(y, x)));
    double range = 1e-3;
    if (!mags.empty()) {
        const size_t k = mags.size() * 99 / 100;
        std::nth_element(mags.begin(), mags.begin() + k, mags.end());
        range = std::max(1e-3, static_cast<double>(mags[k]));
    }
    std::vector<cv::Mat> rows;
    int width = 0;
    for (int i = 0; i < r.set.size(); ++i) {
        const Exemplar& e = r.set.exemplars[i];
        cv::Mat u8;
        e.h.convertTo(u8, CV_8U, 127.5 / range, 127.5);  // -range -> 0, +range -> 255
        cv::Mat colour;
        cv::applyColorMap(u8, colour, cv::COLORMAP_JET);
        colour.setTo(cv::Scalar(90, 90, 90), e.validMask() == 0);
        const double s = static_cast<double>(tileHeight) / e.h.rows;
        cv::Mat a, b;
        cv::resize(colour, a, cv::Size(std::max(1, static_cast<int>(e.h.cols * s)), tileHeight), 0, 0, cv::INTER_AREA);
        if (i < static_cast<int>(r.textures.size()) && !r.textures[i].empty())
            cv::resize(r.textures[i], b, a.size(), 0, 0, cv::INTER_AREA);
        else
            b = cv::Mat(a.size(), CV_8UC3, cv::Scalar(0, 0, 0));
        cv::Mat row;
        cv::hconcat(std::vector<cv::Mat>{a, cv::Mat(a.rows, 4, CV_8UC3, cv::Scalar(255, 255, 255)), b}, row);
        char label[160];
        std::snprintf(label, sizeof label, "%s  %.3f mm/px  colour +-%.2f mm", e.name.c_str(), e.mmPerPixel, range);
        cv::putText(row, label, cv::Point(4, 14), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
        width = std::max(width, row.cols);
        rows.push_back(row);
    }
    for (auto& row : rows)
        if (row.cols < width)
            cv::hconcat(row, cv::Mat(row.rows, width - row.cols, CV_8UC3, cv::Scalar(0, 0, 0)), row);
    std::vector<cv::Mat> spaced;
    for (auto& row : rows) {
        spaced.push_back(row);
        spaced.push_back(cv::Mat(4, width, CV_8UC3, cv::Scalar(255, 255, 255)));
    }
    cv::Mat out;
    cv::vconcat(spaced, out);
    return out;
}

void saveExemplarOutput(ExemplarExtractResult& r, const std::string& folder, bool preview, int previewTileHeight) {
    ensureDirectory(folder);
    r.set.save(folder);
    ExrImage uv;
    uv.add("h", r.uv.h);
    cv::Mat m;
    r.uv.mask.convertTo(m, CV_32F, 1.0 / 255.0);
    uv.add("mask", m);
    writeExr(folder + "/uv_height.exr", uv);
    if (preview) writeImage(folder + "/preview.png", renderExemplarPreview(r, previewTileHeight));
}

}  // namespace wrinkle
