// Projective point-to-plane ICP on analytic ray-cast scenes with known motions.
#include <gtest/gtest.h>

#include "synthetic_depth.hpp"
#include "wrinkle/capture/depth_points.hpp"
#include "wrinkle/capture/face_crop.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/registration/rigid_icp.hpp"

using namespace wrinkle;
using wrinkle::test::AnalyticScene;

namespace {

// Max displacement difference over the points and rotation difference between two poses.
void poseError(const Pose& est, const Pose& truth, const Eigen::MatrixX3d& pts, double& maxMm, double& deg) {
    maxMm = 0;
    for (int i = 0; i < pts.rows(); ++i) {
        const Eigen::Vector3d p = pts.row(i).transpose();
        maxMm = std::max(maxMm, (est * p - truth * p).norm() * 1000);
    }
    deg = rotationAngleDeg(Pose(est.linear() * truth.linear().transpose()));
}

}  // namespace

TEST(RigidIcp, RecoversKnownMotionsNoiseFree) {
    const Intrinsics k = Intrinsics::kinect();
    AnalyticScene scene = AnalyticScene::faceLike();
    scene.withPlane = false;
    const cv::Mat d0 = scene.render(k);
    const PointCloud src = depthToPoints(d0, k);
    ASSERT_GT(src.size(), 5000);
    const Eigen::Vector3d pivot(0, 0, 0.75);
    const std::vector<Pose> motions = {
        wrinkle::test::motionAbout(pivot, {0, 1, 0}, 6.0, {0.01, 0, 0}),
        wrinkle::test::motionAbout(pivot, {1, 0.3, 0}, -5.0, {0, -0.008, 0.01}),
        wrinkle::test::motionAbout(pivot, {0.2, -1, 0.5}, 8.0, {-0.005, 0.004, -0.01}),
        wrinkle::test::motionAbout(pivot, {0, 0, 1}, 10.0, {0.0, 0.0, 0.0}),
    };
    for (size_t m = 0; m < motions.size(); ++m) {
        const cv::Mat d1 = scene.render(k, motions[m]);
        const DepthPyramid target(d1, k, 3);
        ProjectiveIcpOptions o;
        o.iterations = {20, 10, 10};
        const auto r = projectiveIcp(src.points, src.normals, target, Pose::Identity(), o);
        double mm, deg;
        poseError(r.pose, motions[m], src.points, mm, deg);
        SCOPED_TRACE("motion " + std::to_string(m) + ": " + r.report());
        EXPECT_TRUE(r.converged);
        EXPECT_LT(mm, 0.5);
        EXPECT_LT(deg, 0.2);
        EXPECT_LT(r.rmse, 0.0005);
        std::printf("motion %zu: max point error %.4f mm, rotation error %.4f deg, %s\n", m, mm, deg,
                    r.report().c_str());
    }
}

TEST(RigidIcp, RecoversMotionWithKinectLikeNoiseAndBackground) {
    const Intrinsics k = Intrinsics::kinect();
    const AnalyticScene scene = AnalyticScene::faceLike();
    const cv::Mat d0 = scene.render(k, Pose::Identity(), 0.001, 3);
    // Only the head moves: crop it from the source, keep the static wall in the target.
    const FaceCropResult crop = cropFace(d0, k);
    ASSERT_TRUE(crop.found) << crop.report();
    const PointCloud src = depthToPoints(applyCrop(d0, crop), k);
    AnalyticScene moved = scene;
    const Pose truth = wrinkle::test::motionAbout({0, 0, 0.75}, {0.3, 1, 0}, 7.0, {0.006, -0.004, 0.005});
    for (auto& s : moved.spheres) s.c = truth * s.c;
    const cv::Mat d1 = moved.render(k, Pose::Identity(), 0.001, 4);
    const auto r = projectiveIcp(src.points, src.normals, DepthPyramid(d1, k, 3), Pose::Identity(),
                                 ProjectiveIcpOptions{3, {20, 10, 10}});
    double mm, deg;
    poseError(r.pose, truth, src.points, mm, deg);
    std::printf("noisy: max point error %.4f mm, rotation error %.4f deg, %s\n", mm, deg, r.report().c_str());
    EXPECT_LT(mm, 0.5);
    EXPECT_LT(deg, 0.2);
}

TEST(RigidIcp, ReportsFailureOnEmptyTarget) {
    const Intrinsics k = Intrinsics::kinect();
    const cv::Mat d0 = AnalyticScene::faceLike().render(k);
    const PointCloud src = depthToPoints(d0, k, [] { DepthToPointsOptions o; o.stride = 4; return o; }());
    const cv::Mat empty(k.height, k.width, CV_32F, cv::Scalar(0));
    const auto r = projectiveIcp(src.points, src.normals, DepthPyramid(empty, k), Pose::Identity());
    EXPECT_FALSE(r.converged);
    EXPECT_EQ(r.correspondences, 0);
    EXPECT_THROW(DepthPyramid(cv::Mat(10, 10, CV_32F), k), InvalidInputError);
}
