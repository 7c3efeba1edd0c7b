// model/face_fit.hpp beyond the landmarks: the face's outline in the photo matched to the
// model's occluding contour (model/detail_outline.hpp), on face-lab renders of the
// repository's ICT face.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

#include "model/detail_outline.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/facelab/capture_scene.hpp"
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

TEST(FaceFitOutline, ThePhotosOutlineImprovesALandmarkFitOfATurnedHead) {
    // a random person turned 25 degrees, the detector's landmark vertices projected with
    // 2 px of noise: the outline adds what the 68 points do not say (the face's width and
    // depth along the far cheek)
    const FaceModel model = loadDefaultFaceModel();
    const double mm = millimetresPerUnit(model.rig.neutral.units);
    std::mt19937 rng(11);
    std::normal_distribution<double> n01;
    Eigen::VectorXd id(model.numIdentityModes());
    for (int k = 0; k < id.size(); ++k) id[k] = n01(rng);
    const Rig person = model.person(id);
    const CaptureOptions co = photoCamera();
    const Pose pose = frontalHeadPose(person, 0.6, -25.0, 3.0);
    const CaptureFrame f = renderCapture(person, Eigen::VectorXd::Zero(person.numShapes()), pose, co, 5);
    const std::vector<int>& lmv = model.detectorLandmarkVertices.size() == 68 ? model.detectorLandmarkVertices
                                                                              : model.rig.landmarkVertices;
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
