// An independent evaluation set for synthesis (issue 18): skin height fields and
// photos made without anything from the face lab (facelab/*, tests/bench/
// synth_skin_cases.hpp) so that the engine is judged on data whose shapes and
// shading it was not tuned on.
//
// Height (mm, furrows negative): furrows along curved centre lines (a cubic
// through random control points) with unequal walls (left and right half-widths
// differ), raised shoulders beside the groove, tapered ends, depth modulated
// along the line, crossing furrows at other angles, pores (small pits) and
// micro-relief (band-limited noise at two scales).
// Photo (8-bit BGR): Lambert + Blinn-Phong specular, cavity darkening (furrow
// depth below the local mean), blotchy albedo (three noise scales per channel),
// exposure, gamma 2.2 and sensor noise before 8-bit rounding.
// Each style (furrow count, widths, depths, orientation spread, wall asymmetry,
// shoulders, pores) is drawn from the seed, so exemplar and input differ.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

namespace indep {

struct Style {
    int furrows = 20;
    double orientationDeg = 0, spreadDeg = 20;   ///< main direction and per-furrow deviation
    double widthMm[2] = {0.6, 1.8}, depthMm[2] = {0.1, 0.6};
    double wallRatio = 1.6;                       ///< largest ratio of the two half-widths
    double shoulder = 0.25;                       ///< shoulder height as a share of the depth
    double bend = 0.15;                           ///< curvature of the centre lines (share of the length)
    double crossShare = 0.2;                      ///< share of furrows crossing at 50..90 deg
    double poresPerMm2 = 1.5, poreDepthMm = 0.025;
    double microMm = 0.012;
};

struct Shot {
    double azimuthDeg = -110, elevationDeg = 45;  ///< toward the light; azimuth -90 = from the top (y down)
    double ambient = 0.25, specular = 0.12, shininess = 30, cavity = 0.5;
    double exposure = 1.0, noise = 1.6;           ///< noise: sensor sigma in 8-bit levels
    cv::Vec3d tone{0.52, 0.62, 0.82};             ///< BGR albedo
    double blotch = 0.12;
};

inline double uni(std::mt19937_64& g, double a, double b) { return std::uniform_real_distribution<double>(a, b)(g); }

inline Style drawStyle(std::mt19937_64& g) {
    Style s;
    s.furrows = int(uni(g, 12, 30));
    s.orientationDeg = uni(g, -35, 35);
    s.spreadDeg = uni(g, 8, 35);
    const double w0 = uni(g, 0.45, 0.8), d0 = uni(g, 0.08, 0.2);
    s.widthMm[0] = w0;
    s.widthMm[1] = w0 * uni(g, 1.8, 3.2);
    s.depthMm[0] = d0;
    s.depthMm[1] = d0 * uni(g, 2.5, 5.0);
    s.wallRatio = uni(g, 1.2, 2.2);
    s.shoulder = uni(g, 0.1, 0.4);
    s.bend = uni(g, 0.05, 0.3);
    s.crossShare = uni(g, 0.05, 0.3);
    s.poresPerMm2 = uni(g, 0.5, 2.5);
    s.poreDepthMm = uni(g, 0.015, 0.04);
    s.microMm = uni(g, 0.006, 0.02);
    return s;
}

/// Band-limited noise with unit standard deviation (white noise blurred by sigmaPx).
inline cv::Mat noiseField(int n, double sigmaPx, std::mt19937_64& g) {
    cv::Mat m(n, n, CV_32F);
    std::normal_distribution<float> N(0.f, 1.f);
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) m.at<float>(y, x) = N(g);
    cv::GaussianBlur(m, m, cv::Size(0, 0), sigmaPx, sigmaPx, cv::BORDER_REFLECT);
    cv::Scalar mean, sd;
    cv::meanStdDev(m, mean, sd);
    m = (m - mean[0]) / std::max(1e-9, sd[0]);
    return m;
}

/// The height field (mm) of one style on an n x n grid at mmPerPixel.
inline cv::Mat makeHeight(int n, double mmPerPixel, const Style& s, std::mt19937_64& g) {
    cv::Mat h(n, n, CV_32F, cv::Scalar(0));
    for (int k = 0; k < s.furrows; ++k) {
        const bool cross = uni(g, 0, 1) < s.crossShare;
        const double th = (s.orientationDeg + (cross ? uni(g, 50, 90) * (uni(g, 0, 1) < 0.5 ? -1 : 1)
                                                     : uni(g, -s.spreadDeg, s.spreadDeg))) * CV_PI / 180.0;
        const double len = uni(g, 0.35, 1.1) * n;
        const cv::Point2d c(uni(g, -0.1, 1.1) * n, uni(g, -0.1, 1.1) * n), u(std::cos(th), std::sin(th)), v(-u.y, u.x);
        // cubic centre line: a bow plus an S-shaped term
        const double b1 = uni(g, -1, 1) * s.bend * len, b2 = uni(g, -1, 1) * 0.5 * s.bend * len;
        const int segs = 48;
        std::vector<cv::Point2d> pts;
        for (int i = 0; i <= segs; ++i) {
            const double t = double(i) / segs, a = (t - 0.5) * len;
            const double off = b1 * (4 * t * (1 - t) - 2.0 / 3) + b2 * (t - 0.5) * (1 - 2 * std::fabs(t - 0.5)) * 4;
            pts.push_back(c + u * a + v * off);
        }
        const double wl = 0.5 * uni(g, s.widthMm[0], s.widthMm[1]) / mmPerPixel;  // half-widths, px
        const double wr = wl * (uni(g, 0, 1) < 0.5 ? uni(g, 1, s.wallRatio) : 1 / uni(g, 1, s.wallRatio));
        const double depth = uni(g, s.depthMm[0], s.depthMm[1]);
        const double modAmp = uni(g, 0.1, 0.45), modFreq = uni(g, 1, 4), modPhase = uni(g, 0, 2 * CV_PI);
        const double taperA = uni(g, 0.1, 0.3), taperB = uni(g, 0.1, 0.3);  // tapered share at each end
        const double reach = 2.6 * std::max(wl, wr) + 2;
        // pixels near the line only
        cv::Mat near(n, n, CV_8U, cv::Scalar(0));
        for (int i = 0; i < segs; ++i)
            cv::line(near, cv::Point(cvRound(pts[i].x), cvRound(pts[i].y)), cv::Point(cvRound(pts[i + 1].x), cvRound(pts[i + 1].y)),
                     255, int(2 * reach + 2));
        for (int y = 0; y < n; ++y) {
            const uchar* m = near.ptr<uchar>(y);
            float* row = h.ptr<float>(y);
            for (int x = 0; x < n; ++x) {
                if (!m[x]) continue;
                const cv::Point2d p(x, y);
                double best = 1e18, tBest = 0, side = 1;
                for (int i = 0; i < segs; ++i) {
                    const cv::Point2d a = pts[i], d = pts[i + 1] - pts[i];
                    const double L2 = d.dot(d);
                    const double q = std::clamp((p - a).dot(d) / std::max(L2, 1e-12), 0.0, 1.0);
                    const cv::Point2d e = p - (a + d * q);
                    const double dist2 = e.dot(e);
                    if (dist2 < best) { best = dist2; tBest = (i + q) / segs; side = d.x * e.y - d.y * e.x >= 0 ? 1 : -1; }
                }
                const double dist = std::sqrt(best);
                const double w = side > 0 ? wl : wr;
                const double a = dist / w;
                if (a > 2.6) continue;
                const double endA = std::clamp(tBest / taperA, 0.0, 1.0), endB = std::clamp((1 - tBest) / taperB, 0.0, 1.0);
                const double taper = std::sin(0.5 * CV_PI * endA) * std::sin(0.5 * CV_PI * endB);
                const double dep = depth * taper * (1 + modAmp * std::sin(2 * CV_PI * modFreq * tBest + modPhase));
                const double groove = a < 1 ? (1 - a * a) * (1 - a * a) : 0.0;
                const double shoulder = std::exp(-std::pow((a - 1.45) / 0.45, 2));
                row[x] += float(dep * (-groove + s.shoulder * shoulder));
            }
        }
    }
    // pores: small pits at random places
    const int pores = int(s.poresPerMm2 * n * n * mmPerPixel * mmPerPixel);
    cv::Mat pits(n, n, CV_32F, cv::Scalar(0));
    for (int i = 0; i < pores; ++i) {
        const int x = int(uni(g, 0, n)), y = int(uni(g, 0, n));
        pits.at<float>(std::min(y, n - 1), std::min(x, n - 1)) -= float(s.poreDepthMm * uni(g, 0.5, 1.5));
    }
    cv::GaussianBlur(pits, pits, cv::Size(0, 0), 0.08 / mmPerPixel + 0.4, 0, cv::BORDER_REFLECT);
    pits *= 2 * CV_PI * std::pow(0.08 / mmPerPixel + 0.4, 2);  // peak depth about poreDepthMm
    h += pits;
    h += noiseField(n, 1.2, g) * (0.6 * s.microMm) + noiseField(n, 5.0, g) * s.microMm;
    return h;
}

inline double srgbOf(double linear) { return std::pow(std::clamp(linear, 0.0, 1.0), 1 / 2.2); }

/// Renders the photo of height h (mm) under shot p: 8-bit BGR.
inline cv::Mat renderPhoto(const cv::Mat& h, double mmPerPixel, const Shot& p, std::mt19937_64& g) {
    const int n = h.cols;
    const double az = p.azimuthDeg * CV_PI / 180, el = p.elevationDeg * CV_PI / 180;
    const cv::Vec3d L(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    cv::Vec3d H = L + cv::Vec3d(0, 0, 1);
    H /= cv::norm(H);
    cv::Mat local;
    cv::GaussianBlur(h, local, cv::Size(0, 0), 1.2 / mmPerPixel, 0, cv::BORDER_REFLECT);
    const cv::Mat b1 = noiseField(n, 40, g), b2 = noiseField(n, 12, g), b3 = noiseField(n, 3, g);
    std::normal_distribution<double> N(0, p.noise);
    cv::Mat out(n, n, CV_8UC3);
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const int x0 = std::max(0, x - 1), x1 = std::min(n - 1, x + 1), y0 = std::max(0, y - 1), y1 = std::min(n - 1, y + 1);
            const double sx = (h.at<float>(y, x1) - h.at<float>(y, x0)) / ((x1 - x0) * mmPerPixel);
            const double sy = (h.at<float>(y1, x) - h.at<float>(y0, x)) / ((y1 - y0) * mmPerPixel);
            cv::Vec3d nn(-sx, -sy, 1);
            nn /= cv::norm(nn);
            const double diffuse = std::max(0.0, nn.dot(L)), spec = std::pow(std::max(0.0, nn.dot(H)), p.shininess);
            const double below = std::max(0.0, double(local.at<float>(y, x) - h.at<float>(y, x)));
            const double cav = 1 - p.cavity * std::min(1.0, below / 0.4);
            const double blot = 1 + p.blotch * (0.6 * b1.at<float>(y, x) + 0.3 * b2.at<float>(y, x) + 0.1 * b3.at<float>(y, x));
            for (int c = 0; c < 3; ++c) {
                const double alb = p.tone[c] * (c == 2 ? blot : 1 + 0.7 * (blot - 1));  // red blotches strongest
                const double lin = p.exposure * (alb * (p.ambient + (1 - p.ambient) * diffuse) * cav + p.specular * spec);
                out.at<cv::Vec3b>(y, x)[c] = cv::saturate_cast<uchar>(255 * srgbOf(lin) + N(g));
            }
        }
    return out;
}

/// Central-difference gradient of a height image, mm per pixel (one-sided at the border).
inline void centralDifferences(const cv::Mat& h, cv::Mat& gx, cv::Mat& gy) {
    gx.create(h.size(), CV_32F);
    gy.create(h.size(), CV_32F);
    const int W = h.cols, Hh = h.rows;
    for (int y = 0; y < Hh; ++y)
        for (int x = 0; x < W; ++x) {
            const int x0 = std::max(0, x - 1), x1 = std::min(W - 1, x + 1), y0 = std::max(0, y - 1), y1 = std::min(Hh - 1, y + 1);
            gx.at<float>(y, x) = (h.at<float>(y, x1) - h.at<float>(y, x0)) / float(x1 - x0);
            gy.at<float>(y, x) = (h.at<float>(y1, x) - h.at<float>(y0, x)) / float(y1 - y0);
        }
}

/// Pearson correlation of two CV_32F images over a centred crop (border px dropped).
inline double correlation(const cv::Mat& a, const cv::Mat& b, int border = 4) {
    const cv::Rect r(border, border, a.cols - 2 * border, a.rows - 2 * border);
    const cv::Mat x = a(r), y = b(r);
    double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    const double n = double(r.area());
    for (int i = 0; i < r.height; ++i)
        for (int j = 0; j < r.width; ++j) {
            const double u = x.at<float>(i, j), v = y.at<float>(i, j);
            sx += u; sy += v; sxx += u * u; syy += v * v; sxy += u * v;
        }
    const double cov = sxy - sx * sy / n, vx = sxx - sx * sx / n, vy = syy - sy * sy / n;
    return vx > 0 && vy > 0 ? cov / std::sqrt(vx * vy) : 0.0;
}

}  // namespace indep
