// Face-lab detection cases (issue 5 "Must show"): the built-in procedural face
// with known wrinkles (facelab/wrinkle_field.hpp) rendered with varying
// identity, expression, light direction, exposure (+-1 stop) and image noise;
// ground truth mapped from UV space into the image through the renderer's
// triangle-id / barycentric buffers. Shared by tests/detect_test.cpp (a reduced
// set) and tests/bench/detect_bench.cpp (the full set).
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "wrinkle/detect/detection_score.hpp"
#include "wrinkle/detect/landmarks.hpp"
#include "wrinkle/facelab/builtin_face.hpp"
#include "wrinkle/facelab/capture_scene.hpp"
#include "wrinkle/facelab/wrinkle_field.hpp"

namespace wrinkle::test {

struct FaceLabCase {
    std::string name;
    cv::Mat image;                      ///< CV_8UC3 render (noisy)
    FaceLandmarks landmarks;            ///< projected landmark vertices (mesh route)
    std::vector<TruthWrinkle> truth;    ///< salient wrinkles (effective depth >= minSalientDepthMm)
    cv::Mat truthMask;                  ///< CV_8U: pixels on any furrow (any depth)
    std::vector<TruthWrinkle> faint;    ///< present but below the salient depth (not scored for recall)
    std::vector<std::string> truthFamily, faintFamily;  ///< wrinkle family of each truth / faint wrinkle (diagnosis)
    /// Per truth wrinkle: its noise-free contrast in the 8-bit image, the median over
    /// its centre line of max |luminance with wrinkles - luminance without| within 3 px (levels),
    /// after exposure and clipping (computed when FaceLabCaseOptions::contrast).
    std::vector<double> truthContrast;
    /// Outside the rendered mesh, grown by 4 px (the capture path knows its fitted
    /// mesh's coverage): passed as DetectOptions::excludeMask so that the mesh's
    /// cut edges (top of the forehead) are not taken for wrinkles.
    cv::Mat outsideMesh;
};

struct FaceLabCaseOptions {
    int width = 960, height = 720;      ///< image size (px)
    double focalPx = 1400;              ///< camera focal length (px): ~2.8 px per mm at 0.5 m
    double distanceM = 0.5;
    double minSalientDepthMm = 0.1;     ///< a wrinkle counts for recall from this effective depth
    double restAmplitude = 0.6;         ///< wrinkle family amplitude of a relaxed face
    bool wrinkles = true;               ///< false: a wrinkle-free render (pores only)
    /// Exposure of the middle case; the others are one stop under and over. 0.7 puts
    /// the lit face near 0.55 luminance; at the renderer's 1.0, +1 stop (2.0) clips
    /// most of the lit half to white, where no wrinkle is visible at all.
    double baseExposure = 0.7;
    bool contrast = false;              ///< fill FaceLabCase::truthContrast (one more render)
};

/// Case `index` (deterministic): identity index % 4, expression (index / 4) % 5,
/// light index % 3, exposure x0.5 / x1 / x2 of baseExposure by (index / 3) % 3, noise 1 / 2 / 4
/// levels by (index + index / 9) % 3.
inline FaceLabCase makeFaceLabCase(int index, const FaceLabCaseOptions& co = {}) {
    static std::map<int, Rig> rigs;  // builtinFace() is deterministic; cache per identity
    const int id = index % 4;
    if (!rigs.count(id)) {
        FaceLabOptions fo;
        fo.headWidthMm = 140.0 + 8.0 * id;
        fo.noseLengthMm = 0.85 + 0.12 * id;
        rigs[id] = builtinFace(fo);
    }
    const Rig& rig = rigs[id];
    static const char* expressions[5] = {"", "browRaiser", "smile", "browLower", "grin"};
    const std::string expr = expressions[(index / 4) % 5];
    Eigen::VectorXd w = Eigen::VectorXd::Zero(rig.numShapes());
    if (!expr.empty()) {
        const int k = rig.find(expr);
        if (k >= 0) w[k] = 0.8;
    }
    const double exposures[3] = {0.5 * co.baseExposure, co.baseExposure, 2.0 * co.baseExposure};
    const double noises[3] = {1.0, 2.0, 4.0};
    const double exposure = exposures[(index / 3) % 3];
    const double noise = noises[(index + index / 9) % 3];
    const Eigen::Vector3d lights[3] = {{-0.35, -0.45, -1.0}, {0.4, -0.5, -1.0}, {0.0, -0.8, -1.0}};

    WrinkleFieldOptions wo;
    wo.seed = static_cast<std::uint64_t>(index + 1);
    const WrinkleField field = generateWrinkleField(rig.neutral, rig.landmarkVertices, wo);
    Eigen::Vector4d act = wrinkleActivation(rig.names, w, co.restAmplitude);
    if (!co.wrinkles) act.setZero();
    CaptureOptions opt;
    opt.intrinsics = Intrinsics{co.focalPx, co.focalPx, (co.width - 1) * 0.5, (co.height - 1) * 0.5, co.width, co.height};
    opt.render.heightMap = composeWrinkleHeight(field, act);
    opt.render.lights = {DirectionalLight{lights[index % 3], 0.7}};
    opt.depthNoise = false;
    opt.rgb.exposure = exposure;
    opt.rgb.sigma = noise;
    const Pose pose = frontalHeadPose(rig, co.distanceM);
    const CaptureFrame fr = renderCapture(rig, w, pose, opt, static_cast<std::uint64_t>(index + 7));

    FaceLabCase c;
    c.name = "case" + std::to_string(index) + " id" + std::to_string(id) + " " + (expr.empty() ? "neutral" : expr) +
             " light" + std::to_string(index % 3) + " exposure" + std::to_string(exposure).substr(0, 4) + " noise" +
             std::to_string(static_cast<int>(noise));
    c.image = fr.rgb;
    cv::Mat contrastImage;  // |wrinkled - plain| luminance, noise-free, 8-bit levels
    if (co.contrast) {
        CaptureOptions plain = opt;
        plain.render.heightMap = composeWrinkleHeight(field, Eigen::Vector4d::Zero());
        const CaptureFrame fp = renderCapture(rig, w, pose, plain, static_cast<std::uint64_t>(index + 7));
        RgbNoiseOptions clean = opt.rgb;
        clean.sigma = 0;
        cv::Mat a, b;
        cv::cvtColor(applyRgbNoise(fr.clean.rgb, clean, 1), a, cv::COLOR_BGR2GRAY);
        cv::cvtColor(applyRgbNoise(fp.clean.rgb, clean, 1), b, cv::COLOR_BGR2GRAY);
        cv::absdiff(a, b, contrastImage);
        // A furrow under a slanted light shades its flanks (dark one side, bright the
        // other), not always its centre: the largest difference within 3 px.
        cv::dilate(contrastImage, contrastImage, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(7, 7)));
    }
    cv::erode(fr.clean.mask, c.outsideMesh, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(9, 9)));
    c.outsideMesh = c.outsideMesh == 0;
    Camera cam;
    cam.intrinsics = opt.intrinsics;
    cam.worldToCamera = pose;
    const double s = resolveMetresPerUnit(rig.neutral, 0.0);
    c.landmarks = projectMeshLandmarks(rig.reconstruct(w) * s, rig.landmarkVertices, cam);

    // UV-space id maps: centre lines (2 px) and furrow extents (their width), value = wrinkle + 1.
    const int S = field.heightMm.cols;
    cv::Mat centreId = cv::Mat::zeros(S, S, CV_16U), furrowId = cv::Mat::zeros(S, S, CV_16U);
    const double mmPerPx = 0.5 * (field.mmPerPixelU + field.mmPerPixelV);
    for (size_t k = 0; k < field.wrinkles.size(); ++k) {
        std::vector<cv::Point> pts;
        for (const auto& p : field.wrinkles[k].polyline) pts.emplace_back(cvRound(p.x()), cvRound(p.y()));
        const int th = std::max(2, static_cast<int>(std::lround(field.wrinkles[k].widthMm / mmPerPx)));
        cv::polylines(furrowId, std::vector<std::vector<cv::Point>>{pts}, false, cv::Scalar(static_cast<double>(k + 1)), th);
        cv::polylines(centreId, std::vector<std::vector<cv::Point>>{pts}, false, cv::Scalar(static_cast<double>(k + 1)), 2);
    }
    std::vector<TruthWrinkle> all(field.wrinkles.size());
    std::vector<cv::Rect> boxes(field.wrinkles.size());
    std::vector<bool> hasBox(field.wrinkles.size(), false);
    c.truthMask = cv::Mat::zeros(c.image.size(), CV_8U);
    const FaceMesh& m = rig.neutral;
    for (int y = 0; y < c.image.rows; ++y)
        for (int x = 0; x < c.image.cols; ++x) {
            const int t = fr.clean.triangleId.at<int>(y, x);
            if (t < 0) continue;
            const cv::Vec3f b = fr.clean.barycentric.at<cv::Vec3f>(y, x);
            Eigen::Vector2d uv = Eigen::Vector2d::Zero();
            for (int k = 0; k < 3; ++k) uv += b[k] * m.uvs.row(m.uvTriangles(t, k)).transpose();
            const int px = std::clamp(static_cast<int>(std::lround(uv.x() * S - 0.5)), 0, S - 1);
            const int py = std::clamp(static_cast<int>(std::lround((1.0 - uv.y()) * S - 0.5)), 0, S - 1);
            if (field.mask.at<uchar>(py, px) && act.maxCoeff() > 0) c.truthMask.at<uchar>(y, x) = 255;
            if (const int k = centreId.at<unsigned short>(py, px)) all[k - 1].centreline.emplace_back(x, y);
            if (const int k = furrowId.at<unsigned short>(py, px)) {
                const cv::Rect r(x, y, 1, 1);
                boxes[k - 1] = hasBox[k - 1] ? (boxes[k - 1] | r) : r;
                hasBox[k - 1] = true;
            }
        }
    for (size_t k = 0; k < field.wrinkles.size(); ++k) {
        if (all[k].centreline.empty() || !co.wrinkles) continue;
        all[k].box = boxes[k];
        const auto fam = field.wrinkles[k].family;
        const double a = fam == WrinkleFamily::Patch ? 1.0 : act[static_cast<int>(fam)];
        const bool salient = field.wrinkles[k].depthMm * a >= co.minSalientDepthMm;
        (salient ? c.truth : c.faint).push_back(all[k]);
        (salient ? c.truthFamily : c.faintFamily).push_back(toString(fam));
        if (salient && !contrastImage.empty()) {
            std::vector<uchar> v;
            for (const auto& p : all[k].centreline) v.push_back(contrastImage.at<uchar>(cv::Point(cvRound(p.x), cvRound(p.y))));
            std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
            c.truthContrast.push_back(v[v.size() / 2]);
        }
    }
    return c;
}

/// Precision counts region area on salient and faint wrinkles alike (both are real furrows).
inline std::vector<TruthWrinkle> allWrinkles(const FaceLabCase& c) {
    std::vector<TruthWrinkle> v = c.truth;
    v.insert(v.end(), c.faint.begin(), c.faint.end());
    return v;
}

}  // namespace wrinkle::test
