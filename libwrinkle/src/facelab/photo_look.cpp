// A harder colour image of a face-lab frame (see photo_look.hpp): its own shading model
// (varying albedo, Blinn-Phong key light, coloured fill, soft shadow, camera response,
// background, sensor noise); shares nothing with the face fit's shading term.
#include "wrinkle/facelab/photo_look.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "wrinkle/error.hpp"

namespace wrinkle {

namespace {

cv::Point2f pt(const std::vector<Eigen::Vector2d>& lm, int i) {
    return cv::Point2f(float(lm[size_t(i)].x()), float(lm[size_t(i)].y()));
}

/// A filled polygon of landmarks (indices in order), softened by a Gaussian of `blur` px.
cv::Mat regionMask(cv::Size size, const std::vector<cv::Point2f>& poly, double blur) {
    cv::Mat m = cv::Mat::zeros(size, CV_32F);
    std::vector<cv::Point> p;
    for (const cv::Point2f& q : poly) p.emplace_back(int(std::lround(q.x)), int(std::lround(q.y)));
    cv::fillPoly(m, std::vector<std::vector<cv::Point>>{p}, cv::Scalar(1.0));
    if (blur > 0) cv::GaussianBlur(m, m, cv::Size(), blur);
    return m;
}

/// Smooth random field in [-1, 1] (cells of about `cell` px), bicubic upsampling.
cv::Mat smoothField(cv::Size size, double cell, std::mt19937_64& rng) {
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    cv::Mat small(std::max(2, int(size.height / cell) + 2), std::max(2, int(size.width / cell) + 2), CV_32F);
    for (int y = 0; y < small.rows; ++y)
        for (int x = 0; x < small.cols; ++x) small.at<float>(y, x) = u(rng);
    cv::Mat big;
    cv::resize(small, big, size, 0, 0, cv::INTER_CUBIC);
    return big;
}

double smoothstep(double a, double b, double x) {
    const double t = std::clamp((x - a) / (b - a), 0.0, 1.0);
    return t * t * (3 - 2 * t);
}

}  // namespace

cv::Mat renderPhotoLook(const CaptureFrame& fr, const PhotoLookOptions& o, std::uint64_t seed) {
    const cv::Mat& depth = fr.clean.depth;
    const cv::Mat& normals = fr.clean.normals;
    if (depth.empty() || depth.type() != CV_32F || normals.type() != CV_32FC3 || normals.size() != depth.size())
        throw InvalidInputError("renderPhotoLook: the frame has no clean depth (CV_32F) and normals (CV_32FC3) of one size");
    const cv::Size size = depth.size();
    std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ULL + 17);
    const Intrinsics& K = fr.intrinsics;
    const Pose toHead = fr.headPose.inverse();

    // blotches fixed to the skin: centres among the head's vertices (head frame, metres)
    struct Blotch {
        Eigen::Vector3d c;
        double r, a;
        Eigen::Vector3d tint;
    };
    std::vector<Blotch> blotches;
    if (fr.cameraVertices.rows() > 0) {
        std::uniform_int_distribution<Eigen::Index> pick(0, fr.cameraVertices.rows() - 1);
        std::uniform_real_distribution<double> radius(0.006, 0.025), amp(-1.0, 1.0), tint(0.0, 1.0);
        for (int k = 0; k < o.blotchCount; ++k) {
            const Eigen::Vector3d c = toHead * Eigen::Vector3d(fr.cameraVertices.row(pick(rng)).transpose());
            const double t = tint(rng);  // 0: brown (all channels), 1: red (mostly green and blue drop)
            blotches.push_back({c, radius(rng), o.blotches * amp(rng), Eigen::Vector3d(1.0 - 0.7 * t, 1.0, 1.0 + 0.3 * t)});
        }
    }

    // regions from the true landmarks (image space, softened)
    const bool regions = fr.landmarks.size() == 68;
    cv::Mat brow = cv::Mat::zeros(size, CV_32F), beard = brow.clone(), lips = brow.clone(), oily = brow.clone(),
            eyes = brow.clone(), iris = brow.clone(), irisDisc = brow.clone();
    struct EyeBall {
        cv::Point2f centre{0, 0};
        double width = 0, depth = 0;
    };
    std::array<EyeBall, 2> eyeBalls{};
    if (regions) {
        const auto& lm = fr.landmarks;
        const double faceWidth = (lm[16] - lm[0]).norm();
        const double soft = 0.02 * faceWidth;
        const cv::Point2f up = pt(lm, 27) - pt(lm, 33);  // nose base to bridge: "up" on the face
        for (int side = 0; side < 2; ++side) {
            const int a = side == 0 ? 17 : 22;
            std::vector<cv::Point> line;
            for (int i = a; i < a + 5; ++i) {
                const cv::Point2f q = pt(lm, i) - 0.08f * up;
                line.emplace_back(int(std::lround(q.x)), int(std::lround(q.y)));
            }
            cv::polylines(brow, std::vector<std::vector<cv::Point>>{line}, false, cv::Scalar(1.0),
                          std::max(2, int(0.05 * faceWidth)));
        }
        cv::GaussianBlur(brow, brow, cv::Size(), soft);
        std::vector<cv::Point2f> lipPoly, beardPoly, forehead, nose, eyeL, eyeR;
        for (int i = 48; i < 60; ++i) lipPoly.push_back(pt(lm, i));
        lips = regionMask(size, lipPoly, 0.3 * soft);
        for (int i = 2; i <= 14; ++i) beardPoly.push_back(pt(lm, i));
        for (int i : {54, 35, 34, 33, 32, 31, 48}) beardPoly.push_back(pt(lm, i) + (i >= 31 && i <= 35 ? 0.05f * up : cv::Point2f()));
        beard = regionMask(size, beardPoly, 1.5 * soft) - lips;
        cv::max(beard, 0.0, beard);
        for (int i = 17; i <= 26; ++i) forehead.push_back(pt(lm, i) + 0.25f * up);
        for (int i = 26; i >= 17; --i) forehead.push_back(pt(lm, i) + 1.1f * up);
        for (int i : {27, 35, 34, 33, 32, 31}) nose.push_back(pt(lm, i));
        oily = regionMask(size, forehead, 2 * soft) + regionMask(size, nose, soft);
        for (int i = 36; i < 42; ++i) eyeL.push_back(pt(lm, i));
        for (int i = 42; i < 48; ++i) eyeR.push_back(pt(lm, i));
        eyes = regionMask(size, eyeL, 1.0) + regionMask(size, eyeR, 1.0);
        for (const auto* e : {&eyeL, &eyeR}) {
            cv::Point2f c(0, 0);
            for (const cv::Point2f& q : *e) c += q;
            c *= 1.0f / 6.0f;
            cv::circle(iris, c, std::max(1, int(0.45 * cv::norm((*e)[0] - (*e)[3]) * 0.5)), cv::Scalar(1.0), -1);
        }
        irisDisc = iris.clone();
        iris = iris.mul(eyes);
        for (int side = 0; side < 2; ++side) {  // the eye's centre, width and depth (its landmarks on the skin)
            const std::vector<cv::Point2f>& e = side == 0 ? eyeL : eyeR;
            EyeBall& b = eyeBalls[size_t(side)];
            for (const cv::Point2f& q : e) b.centre += q * (1.0f / 6.0f);
            b.width = cv::norm(e[0] - e[3]);
            std::vector<float> zs;
            for (const cv::Point2f& q : e) {
                const int x = std::clamp(int(std::lround(q.x)), 0, size.width - 1),
                          y = std::clamp(int(std::lround(q.y)), 0, size.height - 1);
                if (depth.at<float>(y, x) > 0) zs.push_back(depth.at<float>(y, x));
            }
            if (!zs.empty()) {
                std::nth_element(zs.begin(), zs.begin() + std::ptrdiff_t(zs.size() / 2), zs.end());
                b.depth = zs[zs.size() / 2];
            }
        }
    }
    // holes: pixels without a surface that the background does not reach (the mesh's eye openings,
    // a parted mouth); a photo never shows the background through them
    cv::Mat holes = cv::Mat::zeros(size, CV_8U);
    if (o.fillHoles) {
        cv::Mat open = depth <= 0, labels;
        const int n = cv::connectedComponents(open, labels, 4, CV_32S);
        std::vector<bool> outside(size_t(std::max(n, 1)), false);
        for (int x = 0; x < size.width; ++x)
            outside[size_t(labels.at<int>(0, x))] = outside[size_t(labels.at<int>(size.height - 1, x))] = true;
        for (int y = 0; y < size.height; ++y)
            outside[size_t(labels.at<int>(y, 0))] = outside[size_t(labels.at<int>(y, size.width - 1))] = true;
        for (int y = 0; y < size.height; ++y)
            for (int x = 0; x < size.width; ++x)
                if (open.at<uchar>(y, x) && !outside[size_t(labels.at<int>(y, x))]) holes.at<uchar>(y, x) = 1;
    }
    std::normal_distribution<double> gauss(0.0, 1.0);
    const cv::Mat bgSmooth = smoothField(size, 60.0, rng), bgFine = smoothField(size, 6.0, rng);

    const Eigen::Vector3d L1 = o.keyDirection.normalized(), L2 = o.fillDirection.normalized();
    cv::Mat out(size, CV_8UC3);
    for (int y = 0; y < size.height; ++y)
        for (int x = 0; x < size.width; ++x) {
            const float z = depth.at<float>(y, x);
            Eigen::Vector3d radiance;
            if (z > 0) {
                const cv::Vec3f nv = normals.at<cv::Vec3f>(y, x);
                const Eigen::Vector3d n = Eigen::Vector3d(nv[0], nv[1], nv[2]).normalized();
                const Eigen::Vector3d p((x - K.cx) * z / K.fx, (y - K.cy) * z / K.fy, z);
                const Eigen::Vector3d view = -p.normalized();
                const Eigen::Vector3d h = toHead * p;
                Eigen::Vector3d albedo = o.skin;
                for (const Blotch& b : blotches) {
                    const double d2 = (h - b.c).squaredNorm();
                    if (d2 > 9 * b.r * b.r) continue;
                    const double g = b.a * std::exp(-0.5 * d2 / (b.r * b.r));
                    albedo = albedo.cwiseProduct((Eigen::Vector3d::Ones() + g * b.tint).cwiseMax(0.3));
                }
                const double bw = beard.at<float>(y, x);
                albedo *= (1.0 - o.browDarkening * brow.at<float>(y, x)) *
                          (1.0 - o.beardDarkening * bw) * std::max(0.2, 1.0 + o.stubble * bw * gauss(rng));
                const double lw = lips.at<float>(y, x);
                albedo = albedo.cwiseProduct(Eigen::Vector3d(1.0, 1.0 - o.lipRedness * lw, 1.0 - o.lipRedness * lw));
                const double ew = std::min(1.0f, eyes.at<float>(y, x)), iw = iris.at<float>(y, x);
                albedo = (1 - ew) * albedo + ew * ((1 - iw) * Eigen::Vector3d(0.70, 0.68, 0.66) + iw * Eigen::Vector3d(0.10, 0.07, 0.05));
                // soft shadow band over the subject's right side (head x < -2 cm), on the key light only
                const double shade = 1.0 - o.shadow * smoothstep(0.0, 0.04, -0.02 - h.x());
                const double d1 = std::max(0.0, n.dot(L1)) * shade, d2 = std::max(0.0, n.dot(L2));
                const double ks = o.specular + o.specularOily * std::min(1.0f, oily.at<float>(y, x)) + 0.3 * ew;
                const Eigen::Vector3d half = (L1 + view).normalized();
                const double spec = n.dot(L1) > 0 ? ks * std::pow(std::max(0.0, n.dot(half)), o.shininess) * shade : 0.0;
                radiance = albedo.cwiseProduct(o.keyColor * d1 + o.fillColor * d2 + o.ambient) + spec * o.keyColor;
            } else if (holes.at<uchar>(y, x)) {
                // an eyeball behind the lids (sclera, iris, pupil; a sphere of 0.4 eye widths facing
                // the camera, lit like the skin, a corneal glint), or a dark mouth or nostril far from the eyes
                const EyeBall& b = cv::norm(cv::Point2f(float(x), float(y)) - eyeBalls[0].centre) <
                                           cv::norm(cv::Point2f(float(x), float(y)) - eyeBalls[1].centre)
                                       ? eyeBalls[0]
                                       : eyeBalls[1];
                const cv::Point2f d = cv::Point2f(float(x), float(y)) - b.centre;
                if (b.width > 0 && b.depth > 0 && cv::norm(d) < b.width) {
                    const double R = 0.4 * b.width;
                    const Eigen::Vector3d n = Eigen::Vector3d(d.x / R, d.y / R, -1.0).normalized();
                    const Eigen::Vector3d p((x - K.cx) * b.depth / K.fx, (y - K.cy) * b.depth / K.fy, b.depth);
                    const Eigen::Vector3d view = -p.normalized(), h = toHead * p;
                    const double iw = irisDisc.at<float>(y, x), pupil = cv::norm(d) < 0.09 * b.width ? 1.0 : 0.0;
                    const Eigen::Vector3d albedo = (1 - iw) * Eigen::Vector3d(0.70, 0.68, 0.66) +
                                                   iw * (1 - pupil) * Eigen::Vector3d(0.10, 0.07, 0.05) +
                                                   iw * pupil * Eigen::Vector3d(0.01, 0.01, 0.01);
                    const double shade = 1.0 - o.shadow * smoothstep(0.0, 0.04, -0.02 - h.x());
                    const double d1 = std::max(0.0, n.dot(L1)) * shade, d2 = std::max(0.0, n.dot(L2));
                    const Eigen::Vector3d half = (L1 + view).normalized();
                    const double spec = n.dot(L1) > 0 ? 0.6 * std::pow(std::max(0.0, n.dot(half)), 200.0) * shade : 0.0;
                    radiance = albedo.cwiseProduct(o.keyColor * d1 + o.fillColor * d2 + o.ambient) + spec * o.keyColor;
                } else {
                    radiance = 0.03 * o.skin.cwiseProduct(o.ambient + 0.2 * o.keyColor);
                }
            } else {
                const double g = o.background * std::max(0.05, 1.0 + o.backgroundTexture * (0.7 * bgSmooth.at<float>(y, x) +
                                                                                         0.3 * bgFine.at<float>(y, x)));
                radiance = Eigen::Vector3d(g, g * 0.98, g * 0.94);
            }
            cv::Vec3b& px = out.at<cv::Vec3b>(y, x);
            for (int c = 0; c < 3; ++c) {
                const double level = 255.0 * std::pow(std::clamp(o.exposure * radiance[c], 0.0, 1.0), 1.0 / o.gamma);
                const double sigma = std::sqrt(o.readNoise * o.readNoise + o.shotNoise * o.shotNoise * level);
                px[2 - c] = cv::saturate_cast<uchar>(std::lround(level + sigma * gauss(rng)));
            }
        }
    return out;
}

}  // namespace wrinkle
