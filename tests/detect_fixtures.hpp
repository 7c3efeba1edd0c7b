// Synthetic faces for the detection tests and benchmark: a canonical 68-point
// landmark layout and a shaded image with furrows at known positions, dark
// facial features (brows, eyes, nostrils, lips) that make non-wrinkle edges,
// exposure and noise.
#pragma once

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "wrinkle/detect/landmarks.hpp"

namespace wrinkle::test {

/// iBUG 68 points on a face `width` px wide whose jaw top-left is `origin`
/// (jaw from (0, 0.25 w) round to the chin at (0.5 w, w); brows at ~0.1 w).
inline FaceLandmarks templateLandmarks(cv::Point2f origin, float width) {
    std::vector<cv::Point2f> n;
    for (int i = 0; i <= 16; ++i) {
        const double t = M_PI - i * M_PI / 16.0;
        n.emplace_back(static_cast<float>(0.5 + 0.5 * std::cos(t)), static_cast<float>(0.25 + 0.75 * std::sin(t)));
    }
    const float brow[5][2] = {{0.10f, 0.14f}, {0.17f, 0.10f}, {0.25f, 0.09f}, {0.33f, 0.10f}, {0.41f, 0.12f}};
    for (auto& b : brow) n.emplace_back(b[0], b[1]);
    for (int i = 4; i >= 0; --i) n.emplace_back(1.0f - brow[i][0], brow[i][1]);
    for (float y : {0.22f, 0.32f, 0.42f, 0.52f}) n.emplace_back(0.5f, y);
    const float noseB[5][2] = {{0.41f, 0.58f}, {0.45f, 0.60f}, {0.5f, 0.61f}, {0.55f, 0.60f}, {0.59f, 0.58f}};
    for (auto& b : noseB) n.emplace_back(b[0], b[1]);
    const float eye[6][2] = {{0.195f, 0.26f}, {0.25f, 0.235f}, {0.31f, 0.235f}, {0.365f, 0.26f}, {0.31f, 0.28f}, {0.25f, 0.28f}};
    for (auto& e : eye) n.emplace_back(e[0], e[1]);
    // Right eye: mirror, starting at its inner corner (iBUG order 42..47).
    const int mirror[6] = {3, 2, 1, 0, 5, 4};
    for (int i : mirror) n.emplace_back(1.0f - eye[i][0], eye[i][1]);
    const float mouth[12][2] = {{0.32f, 0.78f}, {0.38f, 0.75f}, {0.45f, 0.73f}, {0.5f, 0.74f}, {0.55f, 0.73f}, {0.62f, 0.75f},
                                {0.68f, 0.78f}, {0.62f, 0.83f}, {0.56f, 0.85f}, {0.5f, 0.855f}, {0.44f, 0.85f}, {0.38f, 0.83f}};
    for (auto& m : mouth) n.emplace_back(m[0], m[1]);
    const float inner[8][2] = {{0.34f, 0.78f}, {0.44f, 0.77f}, {0.5f, 0.775f}, {0.56f, 0.77f},
                               {0.66f, 0.78f}, {0.56f, 0.80f}, {0.5f, 0.805f}, {0.44f, 0.80f}};
    for (auto& m : inner) n.emplace_back(m[0], m[1]);
    FaceLandmarks lm;
    lm.source = "template";
    for (const auto& p : n) lm.points.push_back(origin + p * width);
    lm.faceBox = cv::Rect2f(origin.x, origin.y, width, width);
    lm.facesFound = 1;
    return lm;
}

struct SyntheticFurrow {
    std::vector<cv::Point2f> polyline;  ///< centre line, px
    double depth = 1.0;                 ///< px of height
    double width = 2.0;                 ///< full width at half depth, px
};

struct SyntheticFace {
    cv::Mat image;                      ///< CV_8UC3
    FaceLandmarks landmarks;
    std::vector<SyntheticFurrow> furrows;
    cv::Mat furrowMask;                 ///< CV_8U 255 within the furrows' half-depth width
};

struct SyntheticFaceOptions {
    cv::Size size{640, 480};
    float faceWidth = 300;
    double exposure = 1.0;              ///< multiplies the image (clipped at 255)
    double noiseSigma = 0.0;            ///< Gaussian noise, 8-bit levels
    cv::Point3d towardLight{0.2, -1.0, 1.0};  ///< x right, y down, z toward the camera
    bool features = true;               ///< dark brows, eyes, nostrils, lips
    double depthScale = 1.0;            ///< multiplies every furrow's depth
    unsigned seed = 1;
};

/// Distance from p to segment ab.
inline double segmentDistance(cv::Point2f p, cv::Point2f a, cv::Point2f b) {
    const cv::Point2f ab = b - a;
    const double len2 = ab.dot(ab);
    const double t = len2 > 0 ? std::clamp(static_cast<double>((p - a).dot(ab)) / len2, 0.0, 1.0) : 0.0;
    const cv::Point2f q = a + ab * static_cast<float>(t);
    return std::hypot(p.x - q.x, p.y - q.y);
}

/// A smooth shaded face-like disc with forehead lines, frown lines, crow's feet
/// and nasolabial folds (known polylines), and feature distractors.
inline SyntheticFace makeSyntheticFace(const SyntheticFaceOptions& o = {}) {
    SyntheticFace f;
    const cv::Point2f origin((o.size.width - o.faceWidth) * 0.5f, (o.size.height - o.faceWidth) * 0.5f + 0.06f * o.faceWidth);
    f.landmarks = templateLandmarks(origin, o.faceWidth);
    const float w = o.faceWidth;
    auto P = [&](float x, float y) { return origin + cv::Point2f(x, y) * w; };
    // Forehead lines (horizontal, gently curved), between the brows and the forehead top.
    for (int k = 0; k < 4; ++k) {
        SyntheticFurrow fu;
        const float y = 0.045f - 0.045f * k;
        for (int i = 0; i <= 8; ++i) {
            const float x = 0.2f + 0.6f * i / 8.0f;
            fu.polyline.push_back(P(x, y - 0.02f * std::cos((x - 0.5f) * 3.0f)));
        }
        fu.depth = 1.2 - 0.15 * k;
        fu.width = 2.5;
        f.furrows.push_back(fu);
    }
    // Frown lines (vertical, between the brows).
    for (float x : {0.46f, 0.54f}) f.furrows.push_back({{P(x, 0.07f), P(x, 0.19f)}, 1.0, 2.0});
    // Crow's feet (fans at the outer eye corners).
    for (int side = 0; side < 2; ++side)
        for (int k = -1; k <= 1; ++k) {
            const float sx = side == 0 ? -1.f : 1.f;
            const cv::Point2f a = P(side == 0 ? 0.11f : 0.89f, 0.26f + 0.035f * k);
            const cv::Point2f b = a + cv::Point2f(sx * 0.07f, 0.025f * k) * w;
            f.furrows.push_back({{a, b}, 1.0, 2.0});
        }
    // Nasolabial folds (from beside the nose wing to beside the mouth corner).
    for (int side = 0; side < 2; ++side) {
        const float sx = side == 0 ? 1.f : -1.f;
        const float x0 = side == 0 ? 0.0f : 1.0f;
        f.furrows.push_back({{P(x0 + sx * 0.33f, 0.58f), P(x0 + sx * 0.28f, 0.70f), P(x0 + sx * 0.27f, 0.82f)}, 1.5, 3.0});
    }
    for (auto& fu : f.furrows) fu.depth *= o.depthScale;

    // Height field: smooth dome + furrows (Gaussian cross-section, min over segments).
    cv::Mat h(o.size, CV_32F), albedo(o.size, CV_32FC3);
    f.furrowMask = cv::Mat::zeros(o.size, CV_8U);
    const cv::Point2f centre = P(0.5f, 0.45f);
    for (int y = 0; y < o.size.height; ++y)
        for (int x = 0; x < o.size.width; ++x) {
            const cv::Point2f p(static_cast<float>(x), static_cast<float>(y));
            const double rx = (p.x - centre.x) / (0.75 * w), ry = (p.y - centre.y) / (0.9 * w);
            double v = 0.35 * w * std::sqrt(std::max(0.0, 1.0 - rx * rx - ry * ry));  // dome
            for (const auto& fu : f.furrows) {
                double d = 1e9;
                for (size_t i = 0; i + 1 < fu.polyline.size(); ++i) d = std::min(d, segmentDistance(p, fu.polyline[i], fu.polyline[i + 1]));
                const double sigma = fu.width / 2.355;
                v -= fu.depth * std::exp(-0.5 * d * d / (sigma * sigma));
                if (d <= fu.width * 0.5) f.furrowMask.at<uchar>(y, x) = 255;
            }
            h.at<float>(y, x) = static_cast<float>(v);
            albedo.at<cv::Vec3f>(y, x) = cv::Vec3f(0.55f, 0.66f, 0.86f);
        }
    if (o.features) {
        const auto& L = f.landmarks.points;
        auto poly = [&](int a, int b, cv::Scalar c) {
            std::vector<cv::Point> pts;
            for (int i = a; i <= b; ++i) pts.emplace_back(cvRound(L[i].x), cvRound(L[i].y));
            cv::fillConvexPoly(albedo, pts, c, cv::LINE_AA);
        };
        for (int b : {17, 22}) {  // brows: thick dark bands below the brow points
            std::vector<cv::Point> pts;
            for (int i = b; i < b + 5; ++i) pts.emplace_back(cvRound(L[i].x), cvRound(L[i].y));
            for (int i = b + 4; i >= b; --i) pts.emplace_back(cvRound(L[i].x), cvRound(L[i].y + 0.035f * w));
            cv::fillPoly(albedo, std::vector<std::vector<cv::Point>>{pts}, cv::Scalar(0.2, 0.22, 0.25), cv::LINE_AA);
        }
        poly(36, 41, cv::Scalar(0.15, 0.15, 0.15));
        poly(42, 47, cv::Scalar(0.15, 0.15, 0.15));
        poly(48, 59, cv::Scalar(0.35, 0.35, 0.7));
        for (int i : {32, 34}) cv::circle(albedo, cv::Point(cvRound(L[i].x), cvRound(L[i].y - 0.01f * w)), cvRound(0.015f * w),
                                          cv::Scalar(0.2, 0.2, 0.3), cv::FILLED, cv::LINE_AA);
        cv::GaussianBlur(albedo, albedo, cv::Size(0, 0), 1.0);
    }
    // Lambert + ambient shading of the height field (unit slope: 1 px height per px).
    cv::Point3d l = o.towardLight * (1.0 / cv::norm(o.towardLight));
    std::mt19937 rng(o.seed);
    std::normal_distribution<double> noise(0.0, o.noiseSigma > 0 ? o.noiseSigma : 1.0);
    f.image.create(o.size, CV_8UC3);
    for (int y = 0; y < o.size.height; ++y)
        for (int x = 0; x < o.size.width; ++x) {
            const int x0 = std::max(0, x - 1), x1 = std::min(o.size.width - 1, x + 1);
            const int y0 = std::max(0, y - 1), y1 = std::min(o.size.height - 1, y + 1);
            const double gx = (h.at<float>(y, x1) - h.at<float>(y, x0)) / (x1 - x0);
            const double gy = (h.at<float>(y1, x) - h.at<float>(y0, x)) / (y1 - y0);
            // Height toward the camera: normal = (-gx, -gy, 1) with y down.
            cv::Point3d n(-gx, -gy, 1.0);
            n *= 1.0 / cv::norm(n);
            const double shade = 0.35 + 0.65 * std::max(0.0, n.dot(l));
            const cv::Vec3f a = albedo.at<cv::Vec3f>(y, x);
            cv::Vec3b& out = f.image.at<cv::Vec3b>(y, x);
            for (int c = 0; c < 3; ++c) {
                double v = 255.0 * a[c] * shade * o.exposure;
                if (o.noiseSigma > 0) v += noise(rng);
                out[c] = cv::saturate_cast<uchar>(v);
            }
        }
    return f;
}

}  // namespace wrinkle::test

#include "wrinkle/detect/detection_score.hpp"
#include "wrinkle/detect/wrinkle_regions.hpp"

namespace wrinkle::test {

/// Ground truth of a synthetic face: centre lines sampled every ~1 px, boxes
/// grown by the furrow's full width.
inline std::vector<TruthWrinkle> truthOf(const SyntheticFace& f) {
    std::vector<TruthWrinkle> out;
    for (const auto& fu : f.furrows) {
        TruthWrinkle t;
        for (size_t i = 0; i + 1 < fu.polyline.size(); ++i) {
            const cv::Point2f a = fu.polyline[i], b = fu.polyline[i + 1];
            const int n = std::max(1, static_cast<int>(std::ceil(cv::norm(b - a))));
            for (int k = 0; k < n; ++k) t.centreline.push_back(a + (b - a) * (static_cast<float>(k) / n));
        }
        t.centreline.push_back(fu.polyline.back());
        cv::Rect box = cv::boundingRect(fu.polyline);
        const int g = static_cast<int>(std::ceil(fu.width));
        t.box = cv::Rect(box.x - g, box.y - g, box.width + 2 * g, box.height + 2 * g);
        out.push_back(t);
    }
    return out;
}

/// One of the six synthetic-face cases (3 exposures x 2 noise levels) detected with `options` and scored.
struct SyntheticFaceScore {
    double exposure = 1, noise = 0;
    DetectResult result;
    DetectionScore score;
};
inline std::vector<SyntheticFaceScore> scoreSyntheticFaces(const DetectOptions& options = {}) {
    std::vector<SyntheticFaceScore> out;
    for (double exposure : {0.5, 1.0, 2.0})
        for (double noise : {0.0, 3.0}) {
            SyntheticFaceOptions so;
            so.exposure = exposure;
            so.noiseSigma = noise;
            const SyntheticFace f = makeSyntheticFace(so);
            SyntheticFaceScore c;
            c.exposure = exposure;
            c.noise = noise;
            c.result = detectWrinkleRegions(f.image, f.landmarks, options);
            c.score = scoreDetection(c.result, truthOf(f), f.furrowMask);
            out.push_back(std::move(c));
        }
    return out;
}

}  // namespace wrinkle::test
