// Flat skin patches with known wrinkles, their gradient and a shaded photo.
#include "wrinkle/facelab/skin_patch.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "facelab/detail_wrinkle_raster.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle {

std::string SkinPatch::report() const {
    char b[160];
    std::snprintf(b, sizeof b, "skin patch: %dx%d at %.3f mm/px, %zu furrows", heightMm.cols, heightMm.rows, mmPerPixel,
                  wrinkles.size());
    return b;
}

cv::Mat shadeHeightField(const cv::Mat& h, double mmPerPixel, const SkinPatchOptions& o) {
    if (h.type() != CV_32F || h.empty()) throw InvalidInputError("shadeHeightField: height must be non-empty CV_32F (mm)");
    if (!(mmPerPixel > 0)) throw InvalidInputError("shadeHeightField: mmPerPixel must be > 0");
    if (!(o.towardLight.z() > 0)) throw InvalidInputError("shadeHeightField: the light must be above the skin (z > 0)");
    const Eigen::Vector3d l = o.towardLight.normalized();
    detail::Rng rng(o.seed ^ 0x5EEDULL);
    cv::Mat photo(h.size(), CV_8UC3);
    for (int y = 0; y < h.rows; ++y) {
        const float* r = h.ptr<float>(y);
        const float* up = h.ptr<float>(std::max(0, y - 1));
        const float* dn = h.ptr<float>(std::min(h.rows - 1, y + 1));
        const double sy = (y == 0 || y == h.rows - 1) ? 1.0 : 0.5;
        for (int x = 0; x < h.cols; ++x) {
            const int xl = std::max(0, x - 1), xr = std::min(h.cols - 1, x + 1);
            const double gx = (r[xr] - r[xl]) / ((xr - xl) * mmPerPixel);
            const double gy = (dn[x] - up[x]) * sy / mmPerPixel;
            const Eigen::Vector3d n = Eigen::Vector3d(-gx, -gy, 1.0).normalized();
            const double shade = o.ambient + o.diffuse * std::max(0.0, n.dot(l));
            cv::Vec3b& px = photo.at<cv::Vec3b>(y, x);
            const double noise = o.photoNoiseSigma > 0 ? o.photoNoiseSigma * rng.normal() : 0.0;
            for (int c = 0; c < 3; ++c) px[c] = cv::saturate_cast<uchar>(255.0 * o.exposure * o.skinTone[c] * shade + noise);
        }
    }
    return photo;
}

SkinPatch makeSkinPatch(const SkinPatchOptions& o) {
    if (o.size < 16 || o.size > 8192) throw InvalidInputError("makeSkinPatch: size must be 16..8192");
    if (!(o.mmPerPixel > 0)) throw InvalidInputError("makeSkinPatch: mmPerPixel must be > 0");
    if (!(o.minDepthMm > 0) || o.maxDepthMm < o.minDepthMm || !(o.minWidthMm > 0) || o.maxWidthMm < o.minWidthMm)
        throw InvalidInputError("makeSkinPatch: depth and width ranges must be positive and ordered");
    if (o.wrinkles < 0) throw InvalidInputError("makeSkinPatch: wrinkles must be >= 0");
    if (!(o.towardLight.z() > 0)) throw InvalidInputError("makeSkinPatch: the light must be above the skin (z > 0)");
    detail::Rng rng(o.seed);
    SkinPatch p;
    p.mmPerPixel = o.mmPerPixel;
    p.heightMm = cv::Mat(o.size, o.size, CV_32F, cv::Scalar(0));
    p.mask = cv::Mat(o.size, o.size, CV_8U, cv::Scalar(0));
    detail::PixelToMm map;
    map.A = o.mmPerPixel * Eigen::Matrix2d::Identity();
    const double side = o.size * o.mmPerPixel;
    for (int k = 0; k < o.wrinkles; ++k) {
        const double theta = (o.orientationJitterDeg >= 90 ? rng.uniform(0, 180)
                                                           : o.orientationDeg + rng.uniform(-1, 1) * o.orientationJitterDeg) *
                             M_PI / 180.0;
        const double cx = rng.uniform(0.15, 0.85) * side;
        const double cy = rng.uniform(0.15, 0.85) * side;
        const Eigen::Vector2d c(cx, cy);
        const double L = rng.uniform(0.35, 0.9) * side;
        const Eigen::Vector2d d(std::cos(theta), std::sin(theta)), nrm(-std::sin(theta), std::cos(theta));
        const Eigen::Vector2d ctrl = c + nrm * (o.curvature * L * rng.uniform(-0.5, 0.5));
        Wrinkle w;
        w.family = WrinkleFamily::Patch;
        const double depth = rng.uniform(o.minDepthMm, o.maxDepthMm);
        const double width = rng.uniform(o.minWidthMm, o.maxWidthMm);
        if (detail::rasterFurrow(p.heightMm, p.mask, map, detail::bezier(c - 0.5 * L * d, ctrl, c + 0.5 * L * d), depth,
                                 width, o.sharpness, w))
            p.wrinkles.push_back(w);
    }
    p.heightMm += detail::poreNoise(p.heightMm.size(), o.poreAmplitudeMm, rng);
    // Gradient: central differences (one-sided at the border), mm per mm.
    p.gradient = cv::Mat(p.heightMm.size(), CV_32FC2);
    const cv::Mat& h = p.heightMm;
    for (int y = 0; y < h.rows; ++y) {
        const float* r = h.ptr<float>(y);
        const float* up = h.ptr<float>(std::max(0, y - 1));
        const float* dn = h.ptr<float>(std::min(h.rows - 1, y + 1));
        const double sy = (y == 0 || y == h.rows - 1) ? 1.0 : 0.5;
        for (int x = 0; x < h.cols; ++x) {
            const int xl = std::max(0, x - 1), xr = std::min(h.cols - 1, x + 1);
            p.gradient.at<cv::Vec2f>(y, x) = cv::Vec2f(static_cast<float>((r[xr] - r[xl]) / ((xr - xl) * o.mmPerPixel)),
                                                       static_cast<float>((dn[x] - up[x]) * sy / o.mmPerPixel));
        }
    }
    p.photo = shadeHeightField(p.heightMm, o.mmPerPixel, o);
    return p;
}

}  // namespace wrinkle
