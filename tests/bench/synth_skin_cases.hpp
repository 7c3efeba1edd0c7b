// Synthetic wrinkled-skin cases for the synth tests and benchmark: height fields
// with furrows (mm), Lambert + ambient shaded 8-bit photos, and exemplar sets
// (texture-gradient exemplars rotated like the paper's, or relit ones).
#pragma once

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>

#include "wrinkle/synth/exemplar_set.hpp"
#include "wrinkle/synth/gradient.hpp"

namespace wrinkle::skin {

struct CaseOptions {
    int size = 256;
    double mmPerPixel = 0.25;
    int furrows = 8;
    double orientationDeg = 0;   ///< main furrow direction (0 = horizontal)
    double jitterDeg = 15;       ///< per-furrow deviation
    double minWidthMm = 0.5, maxWidthMm = 2.0, minDepthMm = 0.1, maxDepthMm = 0.8;
    double poreMm = 0.01;
    unsigned seed = 1;
};

/// Height field in mm (furrows negative): curved Gaussian-like furrows of limited length + pores.
inline cv::Mat makeHeight(const CaseOptions& o) {
    cv::RNG rng(o.seed * 7919u + 13u);
    const int n = o.size;
    cv::Mat h(n, n, CV_32F, cv::Scalar(0));
    for (int k = 0; k < o.furrows; ++k) {
        const double th = (o.orientationDeg + rng.uniform(-o.jitterDeg, o.jitterDeg)) * CV_PI / 180.0;
        const double cx = rng.uniform(0.0, double(n)), cy = rng.uniform(0.0, double(n));
        const double half = rng.uniform(0.3, 0.8) * n;  // half length, px
        const double wpx = rng.uniform(o.minWidthMm, o.maxWidthMm) / o.mmPerPixel;
        const double depth = rng.uniform(o.minDepthMm, o.maxDepthMm);
        const double bend = rng.uniform(-1.0, 1.0) * 0.3 / n;
        const double ux = std::cos(th), uy = std::sin(th);
        for (int y = 0; y < n; ++y)
            for (int x = 0; x < n; ++x) {
                const double dx = x - cx, dy = y - cy;
                const double along = dx * ux + dy * uy, across = -dx * uy + dy * ux - bend * along * along;
                const double a = across / (0.5 * wpx);
                const double taper = std::exp(-std::pow(std::max(0.0, std::fabs(along) - 0.7 * half) / (0.3 * half + 1), 2));
                if (std::fabs(a) < 4) h.at<float>(y, x) -= float(depth * std::exp(-a * a) * taper);
            }
    }
    cv::Mat pores(n, n, CV_32F);
    rng.fill(pores, cv::RNG::NORMAL, 0, 1);
    cv::GaussianBlur(pores, pores, cv::Size(0, 0), 1.0);
    cv::Scalar m, s;
    cv::meanStdDev(pores, m, s);
    h += pores * (o.poreMm / std::max(1e-9, s[0]));
    return h;
}

struct Light {
    double azimuthDeg = -90;    ///< direction toward the light in the image plane (-90 = from the top, y down)
    double elevationDeg = 45;   ///< above the skin
    double ambient = 0.35;
};

/// Lambert + ambient shading, 8-bit BGR with a skin tone and exposure.
inline cv::Mat shade(const cv::Mat& h, double mmPerPixel, const Light& L, cv::Vec3d tone = {0.55, 0.66, 0.86},
                     double exposure = 1.0) {
    cv::Mat gx, gy;
    sobelGradient(h, gx, gy);
    const double az = L.azimuthDeg * CV_PI / 180, el = L.elevationDeg * CV_PI / 180;
    const double lx = std::cos(el) * std::cos(az), ly = std::cos(el) * std::sin(az), lz = std::sin(el);
    cv::Mat out(h.size(), CV_8UC3);
    for (int y = 0; y < h.rows; ++y)
        for (int x = 0; x < h.cols; ++x) {
            const double sx = gx.at<float>(y, x) / mmPerPixel, sy = gy.at<float>(y, x) / mmPerPixel;
            const double nn = std::sqrt(sx * sx + sy * sy + 1);
            const double lam = std::max(0.0, (-sx * lx - sy * ly + lz) / nn);
            const double v = exposure * (L.ambient + (1 - L.ambient) * lam);
            for (int c = 0; c < 3; ++c)
                out.at<cv::Vec3b>(y, x)[c] = cv::saturate_cast<uchar>(255.0 * tone[c] * v);
        }
    return out;
}

/// Rotates an image about its centre by deg (counter-clockwise on screen), same size.
inline cv::Mat rotate(const cv::Mat& m, double deg, int interp = cv::INTER_LINEAR) {
    const cv::Mat R = cv::getRotationMatrix2D(cv::Point2f(0.5f * (m.cols - 1), 0.5f * (m.rows - 1)), deg, 1.0);
    cv::Mat out;
    cv::warpAffine(m, out, R, m.size(), interp, cv::BORDER_REFLECT);
    return out;
}

/// The paper's exemplar set: one shaded crop (texture light L) and its rotations
/// (0, 30, ..., 150 deg): texture and height rotated together, G_e = Sobel of the
/// rotated texture. Relit = true: G_e from shading the rotated height under `relight`.
inline ExemplarSet makeExemplarSet(int size, double mmPerPixel, unsigned seed, const Light& textureLight, int count = 6,
                                   bool relit = false, const Light& relight = {}) {
    CaseOptions o;
    o.size = int(std::ceil(size * 1.45));  // large enough that a rotated crop has no border
    o.mmPerPixel = mmPerPixel;
    o.furrows = 10;
    o.seed = seed;
    const cv::Mat hBig = makeHeight(o);
    const cv::Mat tex = shade(hBig, mmPerPixel, textureLight);
    ExemplarSet set;
    const cv::Rect crop((o.size - size) / 2, (o.size - size) / 2, size, size);
    for (int i = 0; i < count; ++i) {
        const double deg = 180.0 * i / count;
        Exemplar e;
        e.name = "r" + std::to_string(int(deg));
        e.rotationDeg = deg;
        e.mmPerPixel = mmPerPixel;
        e.h = rotate(hBig, deg)(crop).clone();
        const cv::Mat img = relit ? shade(rotate(hBig, deg), mmPerPixel, relight) : rotate(tex, deg);
        const cv::Mat g = gradientFromImage(img(crop));
        std::vector<cv::Mat> p;
        cv::split(g, p);
        e.gx = p[0];
        e.gy = p[1];
        set.exemplars.push_back(e);
    }
    return set;
}

/// Pearson correlation, RMSE and spread ratio std(a)/std(b) of a against truth b (CV_32F).
struct Score {
    double correlation = 0, rmse = 0, spreadRatio = 0;
};
inline Score score(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask = {}) {
    double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0, se = 0, n = 0;
    for (int y = 0; y < a.rows; ++y)
        for (int x = 0; x < a.cols; ++x) {
            if (!mask.empty() && !mask.at<uchar>(y, x)) continue;
            const double u = a.at<float>(y, x), v = b.at<float>(y, x);
            sa += u; sb += v; saa += u * u; sbb += v * v; sab += u * v; se += (u - v) * (u - v); n += 1;
        }
    Score s;
    if (n < 2) return s;
    const double va = saa / n - (sa / n) * (sa / n), vb = sbb / n - (sb / n) * (sb / n);
    s.correlation = (sab / n - sa * sb / (n * n)) / std::sqrt(std::max(1e-30, va * vb));
    s.rmse = std::sqrt(se / n);
    s.spreadRatio = std::sqrt(std::max(0.0, va) / std::max(1e-30, vb));
    return s;
}

}  // namespace wrinkle::skin
