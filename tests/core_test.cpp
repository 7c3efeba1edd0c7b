// Core types: FaceMesh validation and normals, Camera projection and JSON, Rig.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "test_support.hpp"
#include "wrinkle/camera.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/face_mesh.hpp"
#include "wrinkle/rig.hpp"

using namespace wrinkle;

TEST(FaceMesh, NormalsOfPlanarQuadPointUp) {
    FaceMesh m = test::unitQuad();
    updateNormals(m);
    ASSERT_TRUE(m.hasNormals());
    for (int i = 0; i < 4; ++i) EXPECT_NEAR((m.normals.row(i) - Eigen::RowVector3d(0, 0, 1)).norm(), 0.0, 1e-12);
}

TEST(FaceMesh, ValidateRejectsEmptyNanAndBadIndices) {
    FaceMesh empty;
    EXPECT_THROW(empty.validate(), InvalidInputError);
    FaceMesh nan = test::unitQuad();
    nan.vertices(2, 1) = std::numeric_limits<double>::quiet_NaN();
    try {
        nan.validate("a.obj");
        FAIL();
    } catch (const InvalidInputError& e) {
        EXPECT_NE(std::string(e.what()).find("a.obj"), std::string::npos);
        EXPECT_NE(std::string(e.what()).find("vertex 2"), std::string::npos);
    }
    FaceMesh bad = test::unitQuad();
    bad.triangles(1, 2) = 7;
    EXPECT_THROW(bad.validate(), InvalidInputError);
    EXPECT_NO_THROW(test::unitQuad().validate());
}

TEST(FaceMesh, Units) {
    EXPECT_EQ(millimetresPerUnit("cm"), 10.0);
    EXPECT_EQ(millimetresPerUnit("m"), 1000.0);
    EXPECT_THROW(millimetresPerUnit("unknown"), InvalidInputError);
}

TEST(Camera, ProjectUnprojectRoundTrip) {
    const Intrinsics k = Intrinsics::kinect();
    const Eigen::Vector3d p(0.1, -0.05, 0.8);
    const Eigen::Vector2d px = k.project(p);
    EXPECT_NEAR(px.x(), 525.0 * 0.1 / 0.8 + 319.5, 1e-12);
    EXPECT_NEAR(px.y(), 525.0 * -0.05 / 0.8 + 239.5, 1e-12);
    EXPECT_NEAR((k.unproject(px.x(), px.y(), 0.8) - p).norm(), 0.0, 1e-12);
}

TEST(Camera, ScaledKeepsPixelCentres) {
    const Intrinsics k = Intrinsics::kinect();
    const Intrinsics h = k.scaled(0.5);
    EXPECT_EQ(h.width, 320);
    const Eigen::Vector3d p(0.02, 0.03, 0.7);
    // The same ray lands on the same physical spot: (u + 0.5) * s - 0.5.
    EXPECT_NEAR(h.project(p).x(), (k.project(p).x() + 0.5) * 0.5 - 0.5, 1e-9);
}

TEST(Camera, JsonRoundTripAndErrors) {
    Camera c;
    c.intrinsics.fx = 600;
    c.worldToCamera = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()) * Eigen::Translation3d(0.1, 0.2, 0.9);
    const Camera back = cameraFromJson(toJson(c));
    EXPECT_TRUE(back.intrinsics == c.intrinsics);
    EXPECT_NEAR((back.worldToCamera.matrix() - c.worldToCamera.matrix()).norm(), 0.0, 1e-12);
    Eigen::Vector2d px;
    EXPECT_TRUE(back.projectWorld(Eigen::Vector3d(0, 0, 0), px));
    nlohmann::json bad = toJson(c);
    bad.erase("fx");
    EXPECT_THROW(cameraFromJson(bad, "cam.json"), InvalidInputError);
    bad = toJson(c);
    bad["rotation"] = std::vector<double>(9, 1.0);
    EXPECT_THROW(cameraFromJson(bad), InvalidInputError);
}

TEST(Rig, ReconstructIsNeutralPlusWeightedDeltas) {
    Rig rig;
    rig.neutral = test::unitQuad();
    rig.names = {"a", "b"};
    rig.deltas = {Eigen::MatrixX3d::Random(4, 3), Eigen::MatrixX3d::Random(4, 3)};
    Eigen::VectorXd w(2);
    w << 0.25, 0.5;
    const Eigen::MatrixX3d E = rig.reconstruct(w);
    EXPECT_NEAR((E - (rig.neutral.vertices + 0.25 * rig.deltas[0] + 0.5 * rig.deltas[1])).norm(), 0.0, 1e-12);
    EXPECT_EQ(rig.find("b"), 1);
    EXPECT_EQ(rig.find("zz"), -1);
    EXPECT_NO_THROW(rig.validate());
    EXPECT_THROW(rig.reconstruct(Eigen::VectorXd(3)), InvalidInputError);
    rig.deltas[1] = Eigen::MatrixX3d::Zero(3, 3);
    EXPECT_THROW(rig.validate(), InvalidInputError);
}
