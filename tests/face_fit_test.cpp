// model/face_fit.hpp beyond the landmarks: the face's outline in the photo matched to the
// model's occluding contour (model/detail_outline.hpp) and the photo's shading
// (model/detail_shading.hpp), on synthetic data and face-lab renders of the repository's
// ICT face.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <random>

#include "model/detail_outline.hpp"
#include "model/detail_shading.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/facelab/capture_scene.hpp"
#include "wrinkle/facelab/photo_look.hpp"
#include "wrinkle/model/default_data.hpp"
#include "wrinkle/model/face_fit.hpp"

using namespace wrinkle;

namespace {

/// The benchmark's camera: 720x900, f = 1300 px.
CaptureOptions photoCamera() {
    CaptureOptions co;
    co.intrinsics.width = 720;
    co.intrinsics.height = 900;
    co.intrinsics.fx = co.intrinsics.fy = 1300;
    co.intrinsics.cx = 359.5;
    co.intrinsics.cy = 449.5;
    co.depthNoise = false;
    return co;
}

double median(std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
    return v[v.size() / 2];
}

/// A random person's identity coefficients: N(0, 1) per mode, drawn from `rng` (which the
/// caller keeps drawing its landmark noise from).
Eigen::VectorXd randomIdentity(const FaceModel& model, std::mt19937& rng) {
    std::normal_distribution<double> n01;
    Eigen::VectorXd id(model.numIdentityModes());
    for (int k = 0; k < id.size(); ++k) id[k] = n01(rng);
    return id;
}

/// The vertices the photo's 68 landmarks stand for (the detector's, else the rig's).
const std::vector<int>& detectorVertices(const FaceModel& model) {
    return model.detectorLandmarkVertices.size() == 68 ? model.detectorLandmarkVertices : model.rig.landmarkVertices;
}

cv::Rect faceBoxOf(const std::vector<Eigen::Vector2d>& points) {
    std::vector<cv::Point2f> p;
    for (const auto& q : points) p.emplace_back(float(q.x()), float(q.y()));
    return cv::boundingRect(p);
}

}  // namespace

TEST(FaceFitOutline, FindsThePhotosEdgeAcrossTheModelsContour) {
    const FaceModel model = loadDefaultFaceModel();
    const CaptureOptions co = photoCamera();
    const CaptureFrame f = renderCapture(model.rig, Eigen::VectorXd::Zero(model.rig.numShapes()),
                                         frontalHeadPose(model.rig, 0.6, 20.0, 0.0), co, 3);
    const detail::OutlineEdges edges(f.rgb, model.rig.neutral, detail::outlineRegion(model, OutlineRegion::Head), 1.5,
                                     faceBoxOf(f.landmarks));
    // the true pose: the edges lie on the projected contour
    const auto exact = edges.match(f.cameraVertices, co.intrinsics, 12.0);
    ASSERT_GT(exact.size(), 100u);
    std::vector<double> d;
    for (const auto& m : exact) d.push_back(std::abs(m.normal.dot(co.intrinsics.project(f.cameraVertices.row(m.vertex).transpose()) - m.edge)));
    EXPECT_LT(median(d), 1.0);
    // the mesh moved 5 px to the right: the contour's right side finds its edge 5 px to its
    // left, the left side 5 px to its right
    Eigen::MatrixX3d moved = f.cameraVertices;
    moved.col(0) += moved.col(2) * (5.0 / co.intrinsics.fx);
    std::vector<double> dx;
    for (const auto& m : edges.match(moved, co.intrinsics, 12.0))
        if (std::abs(m.normal.x()) > 0.9) dx.push_back((co.intrinsics.project(moved.row(m.vertex).transpose()) - m.edge).x());
    ASSERT_GT(dx.size(), 30u);
    EXPECT_NEAR(median(dx), 5.0, 1.0);
}

TEST(FaceFitOutline, TheFaceRegionLeavesOutTheSkullTheEarsAndTheNeck) {
    const FaceModel model = loadDefaultFaceModel();
    const std::vector<bool> face = detail::outlineRegion(model, OutlineRegion::Face);
    const std::vector<bool> head = detail::outlineRegion(model, OutlineRegion::Head);
    ASSERT_EQ(face.size(), size_t(model.numVertices()));
    const Eigen::MatrixX3d& V = model.rig.neutral.vertices;
    Eigen::Index top, back, bottom;
    V.col(1).maxCoeff(&top);
    V.col(2).minCoeff(&back);
    V.col(1).minCoeff(&bottom);
    EXPECT_FALSE(face[size_t(top)]);
    EXPECT_FALSE(face[size_t(back)]);
    EXPECT_FALSE(face[size_t(bottom)]);
    EXPECT_TRUE(head[size_t(top)]);
    for (int i : {2, 8, 14, 30, 36, 45}) EXPECT_TRUE(face[size_t(model.rig.landmarkVertices[size_t(i)])]) << "landmark " << i;
    const auto n = std::count(face.begin(), face.end(), true);
    EXPECT_GT(n, model.numVertices() / 10);
    EXPECT_LT(n, model.numVertices() * 3 / 4);
}

TEST(FaceFitOutline, TheColourGradientFindsSkinAgainstABackgroundOfTheSameGrey) {
    // the head's footprint painted skin-pink on a blue-grey background of the same luminance:
    // the grey image has no edge there, the colour gradient has
    const FaceModel model = loadDefaultFaceModel();
    const CaptureOptions co = photoCamera();
    const CaptureFrame f = renderCapture(model.rig, Eigen::VectorXd::Zero(model.rig.numShapes()),
                                         frontalHeadPose(model.rig, 0.6, 20.0, 0.0), co, 3);
    const cv::Scalar skin(150, 170, 220), background(205, 197, 146);  // BGR; grey 0.114 B + 0.587 G + 0.299 R
    ASSERT_NEAR(0.114 * skin[0] + 0.587 * skin[1] + 0.299 * skin[2],
                0.114 * background[0] + 0.587 * background[1] + 0.299 * background[2], 1.0);
    cv::Mat img(co.intrinsics.height, co.intrinsics.width, CV_8UC3, background);
    const Eigen::MatrixX3i& T = model.rig.neutral.triangles;
    for (Eigen::Index t = 0; t < T.rows(); ++t) {
        cv::Point p[3];
        for (int c = 0; c < 3; ++c) {
            const Eigen::Vector2d q = co.intrinsics.project(f.cameraVertices.row(T(t, c)).transpose());
            p[c] = cv::Point(int(std::lround(q.x())), int(std::lround(q.y())));
        }
        cv::fillConvexPoly(img, p, 3, skin);
    }
    const std::vector<bool> region = detail::outlineRegion(model, OutlineRegion::Face);
    const cv::Rect box = faceBoxOf(f.landmarks);
    const detail::OutlineEdges grey(img, model.rig.neutral, region, 1.5, box, 0.5, false),
        colour(img, model.rig.neutral, region, 1.5, box, 0.5, true);
    const auto withColour = colour.match(f.cameraVertices, co.intrinsics, 12.0);
    ASSERT_GT(withColour.size(), 40u);
    std::vector<double> d;
    for (const auto& m : withColour)
        d.push_back(std::abs(m.normal.dot(co.intrinsics.project(f.cameraVertices.row(m.vertex).transpose()) - m.edge)));
    EXPECT_LT(median(d), 1.0);
    EXPECT_LT(grey.match(f.cameraVertices, co.intrinsics, 12.0).size(), withColour.size() / 4);
}

TEST(FaceFitOutline, TheFaceAndNeckRegionAddsTheNeckButNotTheSkull) {
    const FaceModel model = loadDefaultFaceModel();
    const std::vector<bool> face = detail::outlineRegion(model, OutlineRegion::Face);
    const std::vector<bool> neck = detail::outlineRegion(model, OutlineRegion::FaceAndNeck);
    ASSERT_EQ(neck.size(), size_t(model.numVertices()));
    const Eigen::MatrixX3d& V = model.rig.neutral.vertices;
    Eigen::Index top, bottom;
    V.col(1).maxCoeff(&top);
    V.col(1).minCoeff(&bottom);
    EXPECT_FALSE(neck[size_t(top)]);
    EXPECT_TRUE(neck[size_t(bottom)]);
    for (size_t v = 0; v < face.size(); ++v) {
        if (face[v]) {
            ASSERT_TRUE(neck[v]) << "face vertex " << v << " left out";
        }
    }
    EXPECT_GT(std::count(neck.begin(), neck.end(), true), std::count(face.begin(), face.end(), true));
}

TEST(FaceFitOutline, ThePhotosOutlineImprovesALandmarkFitOfATurnedHead) {
    // a random person turned 25 degrees, the detector's landmark vertices projected with
    // 2 px of noise: the outline adds what the 68 points do not say (the face's width and
    // depth along the far cheek)
    const FaceModel model = loadDefaultFaceModel();
    const double mm = millimetresPerUnit(model.rig.neutral.units);
    std::mt19937 rng(11);
    std::normal_distribution<double> n01;
    const Eigen::VectorXd id = randomIdentity(model, rng);
    const Rig person = model.person(id);
    const CaptureOptions co = photoCamera();
    const Pose pose = frontalHeadPose(person, 0.6, -25.0, 3.0);
    const CaptureFrame f = renderCapture(person, Eigen::VectorXd::Zero(person.numShapes()), pose, co, 5);
    const std::vector<int>& lmv = detectorVertices(model);
    FaceLandmarks lm;
    for (int i = 0; i < 68; ++i) {
        const Eigen::Vector2d p = co.intrinsics.project(f.cameraVertices.row(lmv[size_t(i)]).transpose());
        lm.points.emplace_back(float(p.x() + 2 * n01(rng)), float(p.y() + 2 * n01(rng)));
    }
    lm.faceBox = cv::boundingRect(lm.points);
    ASSERT_TRUE(lm.found());
    FaceFitOptions o;
    o.fitExpressions = false;
    const FaceFit plain = fitFaceModel(model, lm, f.rgb.size(), o);
    o.image = f.rgb;
    o.outlineWeight = 1;
    o.shadingWeight = 0;
    const FaceFit outlined = fitFaceModel(model, lm, f.rgb.size(), o);
    const double ePlain = mm * alignedMeanVertexError(plain.mesh.vertices, person.neutral.vertices);
    const double eOutline = mm * alignedMeanVertexError(outlined.mesh.vertices, person.neutral.vertices);
    EXPECT_LT(eOutline, 0.9 * ePlain) << "outline " << eOutline << " mm, landmarks only " << ePlain << " mm";
    EXPECT_LT(outlined.rmsPx, 4.0) << outlined.report();
    // a photo of another size, a negative trim: refused
    o.image = cv::Mat(100, 100, CV_8UC3, cv::Scalar::all(0));
    EXPECT_THROW(fitFaceModel(model, lm, f.rgb.size(), o), InvalidInputError);
    o.image = f.rgb;
    o.outlineTrim = -1;
    EXPECT_THROW(fitFaceModel(model, lm, f.rgb.size(), o), InvalidInputError);
}

TEST(FaceFitShading, FitsASphericalHarmonicsLightAndShrugsOffOutliers) {
    // normals over a hemisphere toward the camera (-z), intensities from a known light, a
    // tenth of them replaced by dark albedo (brows): the light comes back
    Eigen::Matrix<double, 9, 1> truth;
    truth << 0.5, 0.2, -0.1, -0.3, 0.05, 0.02, -0.04, 0.03, 0.06;
    std::mt19937 rng(3);
    std::normal_distribution<double> n01;
    std::vector<double> I;
    std::vector<Eigen::Vector3d> N;
    for (int i = 0; i < 600; ++i) {
        Eigen::Vector3d n(n01(rng), n01(rng), -std::abs(n01(rng)) - 0.3);
        n.normalize();
        N.push_back(n);
        I.push_back(i % 10 == 0 ? 0.05 : truth.dot(detail::shBasis(n)) + 0.002 * n01(rng));
    }
    double scale = 0;
    const auto light = detail::fitLight(I, N, scale);
    EXPECT_LT((light - truth).norm(), 0.02) << light.transpose();
    EXPECT_LT(scale, 0.01);
    // the basis' derivative matches a finite difference
    Eigen::Matrix<double, 9, 3> d;
    const Eigen::Vector3d n = Eigen::Vector3d(0.3, -0.2, -0.9).normalized();
    detail::shBasis(n, &d);
    for (int c = 0; c < 3; ++c) {
        Eigen::Vector3d e = Eigen::Vector3d::Zero();
        e[c] = 1e-6;
        EXPECT_LT(((detail::shBasis(n + e) - detail::shBasis(n - e)) / 2e-6 - d.col(c)).norm(), 1e-6);
    }
}

TEST(FaceFitShading, TheShadingImageReadsTheChosenColourChannel) {
    // blue 40, green 100, red a ramp 100..227 left to right: the red channel is read as it is
    // (value and gradient), the grey mixes all three, a channel outside 0..2 is refused
    cv::Mat bgr(32, 128, CV_8UC3);
    for (int y = 0; y < bgr.rows; ++y)
        for (int x = 0; x < bgr.cols; ++x) bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(40, 100, uchar(100 + x));
    const detail::ShadingImage red(bgr, 0, {}, 2), grey(bgr, 0, {}, -1);
    double v = 0;
    Eigen::Vector2d g;
    ASSERT_TRUE(red.sample(64, 16, v, g));
    EXPECT_NEAR(v, 164.0 / 255, 1e-3);
    EXPECT_NEAR(g.x(), 1.0 / 255, 1e-4);
    ASSERT_TRUE(grey.sample(64, 16, v, g));
    EXPECT_NEAR(v, (0.114 * 40 + 0.587 * 100 + 0.299 * 164) / 255, 2.0 / 255);
    double slope = 0;  // the grey is 8-bit: its slope, averaged over the ramp
    for (int x = 10; x < 118; ++x) {
        ASSERT_TRUE(grey.sample(x, 16, v, g));
        slope += g.x() / 108;
    }
    EXPECT_NEAR(slope, 0.299 / 255, 0.03 / 255);
    EXPECT_THROW(detail::ShadingImage(bgr, 0, {}, 3), InvalidInputError);
}

TEST(FaceFitShading, SkinMaskKeepsCheeksAndForeheadAndCutsEyesAndLips) {
    const FaceModel model = loadDefaultFaceModel();
    const CaptureOptions co = photoCamera();
    const double mm = millimetresPerUnit(model.rig.neutral.units);
    Camera cam;
    cam.intrinsics = co.intrinsics;
    cam.worldToCamera = frontalHeadPose(model.rig, 0.6);
    std::vector<cv::Point2f> p;
    for (int v : model.rig.landmarkVertices) {
        Eigen::Vector2d q;
        ASSERT_TRUE(cam.projectWorld(model.rig.neutral.vertices.row(v).transpose() * (mm / 1000), q));
        p.emplace_back(float(q.x()), float(q.y()));
    }
    const cv::Mat skin = detail::skinMask(p, cv::Size(720, 900));
    auto at = [&](const cv::Point2f& q) { return skin.at<uchar>(int(std::lround(q.y)), int(std::lround(q.x))) != 0; };
    const cv::Point2f eye = 0.5f * (p[37] + p[40]), lip = 0.5f * (p[51] + p[62]);
    EXPECT_FALSE(at(eye));
    EXPECT_FALSE(at(lip));
    EXPECT_FALSE(at(p[19]));                                 // brow
    EXPECT_TRUE(at(0.5f * (p[2] + p[31])));                  // cheek
    EXPECT_TRUE(at(0.5f * (p[21] + p[22]) - cv::Point2f(0, 0.1f * float(cv::boundingRect(p).width))));  // forehead
    EXPECT_FALSE(at(cv::Point2f(5, 5)));                     // background
}

TEST(FaceFitShading, TheSkinMaskReachesUnderTheJawOnlyWhenAskedTo) {
    // a face-lab render's true landmarks: with neck 0.3 the mask adds the skin under the chin
    // (down to 0.3 face widths below it), nothing above the jaw changes, the rest stays out
    const FaceModel model = loadDefaultFaceModel();
    const CaptureOptions co = photoCamera();
    const CaptureFrame f = renderCapture(model.rig, Eigen::VectorXd::Zero(model.rig.numShapes()),
                                         frontalHeadPose(model.rig, 0.6, 0.0, 0.0), co, 3);
    std::vector<cv::Point2f> p;
    for (const auto& q : f.landmarks) p.emplace_back(float(q.x()), float(q.y()));
    const cv::Size size(co.intrinsics.width, co.intrinsics.height);
    const cv::Mat face = detail::skinMask(p, size), neck = detail::skinMask(p, size, 0.3);
    const double width = cv::boundingRect(p).width;
    const cv::Point chin(int(p[8].x), int(p[8].y));
    EXPECT_EQ(face.at<uchar>(chin.y + int(0.15 * width), chin.x), 0);
    EXPECT_EQ(neck.at<uchar>(chin.y + int(0.15 * width), chin.x), 255);
    EXPECT_EQ(neck.at<uchar>(chin.y + int(0.4 * width), chin.x), 0);
    EXPECT_EQ(cv::countNonZero(face & ~neck), 0);  // the neck mask only adds
    EXPECT_GT(cv::countNonZero(neck), cv::countNonZero(face) * 11 / 10);
}

TEST(FaceFitShading, HiddenVerticesAreNotVisible) {
    // two squares, the near one covering the far one's centre: the far centre is hidden, its
    // corners (outside the near square) are seen
    Eigen::MatrixX3d V(8, 3);
    V << -0.05, -0.05, 0.5, 0.05, -0.05, 0.5, 0.05, 0.05, 0.5, -0.05, 0.05, 0.5,  // near
        -0.2, -0.2, 0.8, 0.2, -0.2, 0.8, 0.2, 0.2, 0.8, -0.2, 0.2, 0.8;            // far (corners)
    Eigen::MatrixX3i T(4, 3);
    T << 0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7;
    Intrinsics k;
    k.width = 200;
    k.height = 200;
    k.fx = k.fy = 300;
    k.cx = k.cy = 99.5;
    auto vis = detail::visibleVertices(V, T, k);
    for (int v = 0; v < 8; ++v) EXPECT_TRUE(vis[size_t(v)]) << v;
    // a far vertex behind the near square's middle
    Eigen::MatrixX3d W(9, 3);
    W.topRows(8) = V;
    W.row(8) << 0.0, 0.0, 0.8;
    Eigen::MatrixX3i T2(4, 3);
    T2 << 0, 1, 2, 0, 2, 3, 4, 5, 8, 5, 6, 8;
    vis = detail::visibleVertices(W, T2, k);
    EXPECT_FALSE(vis[8]);
    EXPECT_TRUE(vis[4]);
}

namespace {
/// The outline test's person turned by -25 deg, its render and landmarks (the true
/// projections of the detector's vertices plus 2 px noise).
struct TurnedHead {
    Rig person;
    CaptureFrame frame;
    FaceLandmarks lm;
};
TurnedHead turnedHead(const FaceModel& model) {
    std::mt19937 rng(11);
    std::normal_distribution<double> n01;
    const Eigen::VectorXd id = randomIdentity(model, rng);
    TurnedHead c{model.person(id), {}, {}};
    const CaptureOptions co = photoCamera();
    c.frame = renderCapture(c.person, Eigen::VectorXd::Zero(c.person.numShapes()), frontalHeadPose(c.person, 0.6, -25.0, 3.0),
                            co, 5);
    const std::vector<int>& lmv = detectorVertices(model);
    for (int i = 0; i < 68; ++i) {
        const Eigen::Vector2d p = co.intrinsics.project(c.frame.cameraVertices.row(lmv[size_t(i)]).transpose());
        c.lm.points.emplace_back(float(p.x() + 2 * n01(rng)), float(p.y() + 2 * n01(rng)));
    }
    c.lm.faceBox = cv::boundingRect(c.lm.points);
    return c;
}
}  // namespace

TEST(FaceFitShading, ThePhotosShadingImprovesALandmarkFitOfATurnedHead) {
    // the render's shading adds the face's relief (the default weight: the one the pipeline uses on a photo)
    const FaceModel model = loadDefaultFaceModel();
    const double mm = millimetresPerUnit(model.rig.neutral.units);
    const TurnedHead c = turnedHead(model);
    const cv::Mat& rgb = c.frame.rgb;
    FaceFitOptions o;
    o.fitExpressions = false;
    const FaceFit plain = fitFaceModel(model, c.lm, rgb.size(), o);
    o.image = rgb;  // the default shading weight
    const FaceFit shaded = fitFaceModel(model, c.lm, rgb.size(), o);
    const double ePlain = mm * alignedMeanVertexError(plain.mesh.vertices, c.person.neutral.vertices);
    const double eShaded = mm * alignedMeanVertexError(shaded.mesh.vertices, c.person.neutral.vertices);
    EXPECT_LT(eShaded, 0.8 * ePlain) << "shading " << eShaded << " mm, landmarks only " << ePlain << " mm";
    EXPECT_LT(shaded.rmsPx, 4.0) << shaded.report();
    o.shadingSamples = 0;
    EXPECT_THROW(fitFaceModel(model, c.lm, rgb.size(), o), InvalidInputError);
    o.shadingSamples = 400;
    o.shadingAlbedoSmooth = -1;
    EXPECT_THROW(fitFaceModel(model, c.lm, rgb.size(), o), InvalidInputError);
}

TEST(FaceFitShading, ALocalAlbedoAndHighlightTrimKeepTheShadingUsefulOnAHarderRender) {
    // the same head re-shaded with blotches, a beard, red lips, highlights, a fill light, a
    // grey background and noise (facelab/photo_look.hpp): the term's one-albedo Lambertian
    // assumptions broken; with a local albedo and highlights trimmed it still helps
    const FaceModel model = loadDefaultFaceModel();
    const double mm = millimetresPerUnit(model.rig.neutral.units);
    const TurnedHead c = turnedHead(model);
    const cv::Mat rgb = renderPhotoLook(c.frame, {}, 5);
    FaceFitOptions o;
    o.fitExpressions = false;
    const FaceFit plain = fitFaceModel(model, c.lm, rgb.size(), o);
    o.image = rgb;
    o.shadingAlbedoSmooth = 0.1;
    o.shadingHighlightTrim = 2.5;
    const FaceFit robust = fitFaceModel(model, c.lm, rgb.size(), o);
    const double ePlain = mm * alignedMeanVertexError(plain.mesh.vertices, c.person.neutral.vertices);
    const double eRobust = mm * alignedMeanVertexError(robust.mesh.vertices, c.person.neutral.vertices);
    std::printf("harder render: landmarks only %.2f mm, shading (local albedo, highlight trim) %.2f mm\n", ePlain, eRobust);
    EXPECT_LT(eRobust, 0.9 * ePlain) << "robust shading " << eRobust << " mm, landmarks only " << ePlain << " mm";
}

TEST(FaceFit, BrowLandmarksWeighLessThanTheEyesNoseAndMouth) {
    // a detector that reads the brows' hair a few mm above where the calibration put them
    // (brows differ between people more than the skull under them): the brows shifted up by
    // 5 % of the face width; the default brow weight keeps that from bending the face
    const FaceModel model = loadDefaultFaceModel();
    const double mm = millimetresPerUnit(model.rig.neutral.units);
    TurnedHead c = turnedHead(model);
    const float up = float(0.05 * c.lm.faceWidth());
    for (int i = 17; i < 27; ++i) c.lm.points[size_t(i)].y -= up;
    FaceFitOptions o;
    const FaceFit byDefault = fitFaceModel(model, c.lm, c.frame.rgb.size(), o);
    o.browWeight = 1.0;
    const FaceFit even = fitFaceModel(model, c.lm, c.frame.rgb.size(), o);
    const double eDefault = mm * alignedMeanVertexError(byDefault.mesh.vertices, c.person.neutral.vertices);
    const double eEven = mm * alignedMeanVertexError(even.mesh.vertices, c.person.neutral.vertices);
    std::printf("brows 5 %% high: default brow weight %.2f mm, brows weighed as the other inner landmarks %.2f mm\n",
                eDefault, eEven);
    EXPECT_LT(eDefault, 0.9 * eEven);
    o.browWeight = -1;
    EXPECT_THROW(fitFaceModel(model, c.lm, c.frame.rgb.size(), o), InvalidInputError);
}

TEST(FaceFit, RobustLandmarkWeightsIgnoreOneGrossOutlier) {
    // 68 detections about 1.5 px from their projections, one 40 px off: only that one loses its weight
    std::mt19937 rng(3);
    std::normal_distribution<double> n01;
    std::vector<Eigen::Vector2d> projected;
    std::vector<cv::Point2f> points;
    for (int i = 0; i < 68; ++i) {
        projected.emplace_back(100.0 + 3 * i, 200.0 + (i % 7) * 5);
        points.emplace_back(float(projected.back().x() + 1.5 * n01(rng)), float(projected.back().y() + 1.5 * n01(rng)));
    }
    points[57].y += 40.0f;
    points[3].x += 40.0f;  // the jaw keeps its weight (its points are matched to the silhouette)
    const std::vector<double> w = robustLandmarkWeights(projected, points, 1.0, 2.385);
    ASSERT_EQ(w.size(), 68u);
    EXPECT_LT(w[57], 0.03);
    std::vector<double> others;
    for (int i = 17; i < 68; ++i)
        if (i != 57) {
            EXPECT_GT(w[size_t(i)], 0.3) << i;  // a Cauchy weight: soft, no point of the noise is cut
            others.push_back(w[size_t(i)]);
        }
    EXPECT_GT(median(others), 0.8);
    for (int i = 0; i < 17; ++i) EXPECT_EQ(w[size_t(i)], 1.0) << i;
    // a noise floor: with every detection on its projection no weight drops
    const std::vector<cv::Point2f> exact(68, cv::Point2f(0, 0));
    const std::vector<Eigen::Vector2d> zero(68, Eigen::Vector2d::Zero());
    for (double x : robustLandmarkWeights(zero, exact, 2.0, 2.385)) EXPECT_EQ(x, 1.0);
    EXPECT_THROW(robustLandmarkWeights(projected, std::vector<cv::Point2f>(67), 1.0, 2.385), InvalidInputError);
    EXPECT_THROW(robustLandmarkWeights(projected, points, 1.0, 0.0), InvalidInputError);
}

TEST(FaceFit, RobustLandmarkWeightsKeepAMisreadMouthFromBendingTheFace) {
    // the lower lip's three middle points read 8 % of the face width too low (a detector's gross
    // miss); the robust weights (IRLS) bring the fit back near the one without the miss
    const FaceModel model = loadDefaultFaceModel();
    const double mm = millimetresPerUnit(model.rig.neutral.units);
    TurnedHead c = turnedHead(model);
    const cv::Size size = c.frame.rgb.size();
    FaceFitOptions o;
    o.landmarkRobust = 0;  // plain least squares first (the default is robust)
    const double clean =
        mm * alignedMeanVertexError(fitFaceModel(model, c.lm, size, o).mesh.vertices, c.person.neutral.vertices);
    const float down = float(0.08 * c.lm.faceWidth());
    for (int i : {56, 57, 58}) c.lm.points[size_t(i)].y += down;
    const double missed =
        mm * alignedMeanVertexError(fitFaceModel(model, c.lm, size, o).mesh.vertices, c.person.neutral.vertices);
    o.landmarkRobust = 2.385;
    o.robustRounds = 2;
    const FaceFit robust = fitFaceModel(model, c.lm, size, o);
    const double eRobust = mm * alignedMeanVertexError(robust.mesh.vertices, c.person.neutral.vertices);
    std::printf("lower lip 8 %% low: clean %.2f mm, with the miss %.2f mm, robust weights %.2f mm\n", clean, missed,
                eRobust);
    EXPECT_GT(missed, clean + 0.1);  // the miss matters
    EXPECT_LT(eRobust - clean, 0.5 * (missed - clean));
    o.landmarkRobust = -1;
    EXPECT_THROW(fitFaceModel(model, c.lm, size, o), InvalidInputError);
}

TEST(FaceFit, TheIdentityPriorFollowsTheLandmarksMeasuredNoise) {
    // the model's own landmark vertices projected, plus Gaussian noise of a known std (each
    // landmark's over its weight: the jaw and brows noisier, as the fit assumes): the noise the
    // fit measures from its residuals is that std, and the identity prior loosens where it is small
    const FaceModel model = loadDefaultFaceModel();
    const double mm = millimetresPerUnit(model.rig.neutral.units);
    std::mt19937 rng(17);
    std::normal_distribution<double> n01;
    const Eigen::VectorXd id = randomIdentity(model, rng);
    const Rig person = model.person(id);
    const CaptureOptions co = photoCamera();
    const CaptureFrame frame =
        renderCapture(person, Eigen::VectorXd::Zero(person.numShapes()), frontalHeadPose(person, 0.6, 12.0, 3.0), co, 5);
    const std::vector<int>& lmv = detectorVertices(model);
    FaceFitOptions o;
    o.contour = false;  // the jaw on its fixed vertices: the model is exact, only the noise differs
    o.identityFromNoise = true;
    auto landmarks = [&](double sigmaPx) {
        FaceLandmarks lm;
        for (int i = 0; i < 68; ++i) {
            const double s = sigmaPx / (i < 17 ? o.jawWeight : i < 27 ? o.browWeight : 1.0);
            const Eigen::Vector2d p = co.intrinsics.project(frame.cameraVertices.row(lmv[size_t(i)]).transpose());
            lm.points.emplace_back(float(p.x() + s * n01(rng)), float(p.y() + s * n01(rng)));
        }
        lm.faceBox = cv::boundingRect(lm.points);
        return lm;
    };
    const FaceLandmarks sharp = landmarks(0.8), noisy = landmarks(5.0);
    const cv::Size size = frame.rgb.size();
    const FaceFit a = fitFaceModel(model, sharp, size, o), b = fitFaceModel(model, noisy, size, o);
    o.identityFromNoise = false;
    const FaceFit fixed = fitFaceModel(model, sharp, size, o);
    const double eA = mm * alignedMeanVertexError(a.mesh.vertices, person.neutral.vertices);
    const double eFixed = mm * alignedMeanVertexError(fixed.mesh.vertices, person.neutral.vertices);
    std::printf("landmark noise 0.8 / 5 px measured as %.2f / %.2f px (dof %.1f / %.1f), identity prior std %.2f / %.2f; "
                "0.8 px: %.2f mm against %.2f with the fixed prior %.2f\n",
                a.landmarkNoisePx, b.landmarkNoisePx, a.landmarkDof, b.landmarkDof, a.identitySigma, b.identitySigma, eA,
                eFixed, fixed.identitySigma);
    EXPECT_NEAR(a.landmarkNoisePx / 0.8, 1.0, 0.3);
    EXPECT_NEAR(b.landmarkNoisePx / 5.0, 1.0, 0.3);
    EXPECT_GT(a.landmarkDof, 6.0);  // at least the pose and focal length
    EXPECT_GT(a.identitySigma, 2.0 * b.identitySigma);
    EXPECT_LT(eA, eFixed - 0.1);  // sharp landmarks: the identity goes further from the mean face
    EXPECT_EQ(fixed.landmarkNoisePx, 0.0);
    EXPECT_EQ(fixed.identitySigma, o.identitySigma);
    o.identityFromNoise = true;
    o.identityModelSigma = 0;
    EXPECT_THROW(fitFaceModel(model, sharp, size, o), InvalidInputError);
}
