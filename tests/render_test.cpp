// Renderer and noise model against analytic answers.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/core.hpp>

#include "test_support.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/render/height_colours.hpp"
#include "wrinkle/render/kinect_noise.hpp"
#include "wrinkle/render/preview.hpp"
#include "wrinkle/render/renderer.hpp"
#include "wrinkle/render/shading_normals.hpp"

using namespace wrinkle;

namespace {

/// A square of side 2*half (metres) in the plane z = depth, with UVs over [0,1]^2,
/// counter-clockwise seen from the camera (its outside faces -z).
FaceMesh square(double half, double depth, int n = 1) {
    FaceMesh m;
    m.units = "m";
    m.vertices.resize((n + 1) * (n + 1), 3);
    m.uvs.resize((n + 1) * (n + 1), 2);
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
            const double u = double(i) / n, v = double(j) / n;
            m.vertices.row(j * (n + 1) + i) << -half + 2 * half * u, half - 2 * half * v, depth;
            m.uvs.row(j * (n + 1) + i) << u, 1 - v;
        }
    m.triangles.resize(2 * n * n, 3);
    int f = 0;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const int a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
            // Camera y points down: screen "up" is world -y, so this is CCW seen from -z.
            m.triangles.row(f++) << a, b, d;
            m.triangles.row(f++) << a, d, c;
        }
    m.uvTriangles = m.triangles;
    return m;
}

FaceMesh sphere(double r, const Eigen::Vector3d& c, int nu, int nv) {
    FaceMesh m;
    m.units = "m";
    m.vertices.resize(nu * (nv + 1), 3);
    for (int j = 0; j <= nv; ++j)
        for (int i = 0; i < nu; ++i) {
            const double th = M_PI * j / nv, ph = 2 * M_PI * i / nu;
            m.vertices.row(j * nu + i) = (c + r * Eigen::Vector3d(std::sin(th) * std::cos(ph), std::cos(th),
                                                                   std::sin(th) * std::sin(ph)))
                                             .transpose();
        }
    std::vector<Eigen::Vector3i> t;
    for (int j = 0; j < nv; ++j)
        for (int i = 0; i < nu; ++i) {
            const int a = j * nu + i, b = j * nu + (i + 1) % nu, cc = a + nu, d = b + nu;
            t.emplace_back(a, b, d);
            t.emplace_back(a, d, cc);
        }
    m.triangles.resize(t.size(), 3);
    for (size_t k = 0; k < t.size(); ++k) m.triangles.row(k) = t[k].transpose();
    return m;
}

}  // namespace

TEST(Render, FrontalPlaneDepthNormalsAndBarycentrics) {
    Camera cam;
    const RenderResult r = render(square(1.0, 0.8), cam);
    ASSERT_EQ(r.depth.cols, 640);
    ASSERT_EQ(r.coveredPixels, 640 * 480);
    for (int y = 0; y < 480; y += 37)
        for (int x = 0; x < 640; x += 41) {
            EXPECT_NEAR(r.depth.at<float>(y, x), 0.8, 1e-6);
            const cv::Vec3f n = r.normals.at<cv::Vec3f>(y, x);
            EXPECT_NEAR(n[2], -1.0, 1e-6);
            EXPECT_EQ(r.mask.at<uchar>(y, x), 255);
        }
    EXPECT_EQ(r.depthMillimetres().at<std::uint16_t>(240, 320), 800);
}

TEST(Render, TiltedPlaneMatchesRayIntersection) {
    // A plane through (0,0,0.7) turned 40 degrees about y, seen by a moved camera.
    FaceMesh m = square(0.6, 0.0, 8);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(40 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
    for (int i = 0; i < m.numVertices(); ++i) m.vertices.row(i) = (R * m.vertices.row(i).transpose()).transpose();
    m.vertices.col(2).array() += 0.7;
    m.vertices *= 1000.0;  // the mesh in millimetres
    m.units = "mm";
    Camera cam;
    cam.worldToCamera.translation() = Eigen::Vector3d(0.05, -0.02, 0.1);
    const RenderResult r = render(m, cam);
    const Eigen::Vector3d n = R * Eigen::Vector3d(0, 0, -1);
    const Eigen::Vector3d p0 = Eigen::Vector3d(0, 0, 0.7) + cam.worldToCamera.translation();
    int checked = 0;
    for (int y = 5; y < 480; y += 23)
        for (int x = 3; x < 640; x += 29) {
            if (r.triangleId.at<int>(y, x) < 0) continue;
            const Eigen::Vector3d d = cam.intrinsics.unproject(x, y, 1.0);
            const double z = n.dot(p0) / n.dot(d);
            EXPECT_NEAR(r.depth.at<float>(y, x), z, 2e-6 * z);
            const cv::Vec3f rn = r.normals.at<cv::Vec3f>(y, x);
            EXPECT_NEAR(rn[0], n.x(), 1e-5);
            EXPECT_NEAR(rn[2], n.z(), 1e-5);
            // Perspective-correct barycentrics reproduce the 3D point.
            const int f = r.triangleId.at<int>(y, x);
            const cv::Vec3f b = r.barycentric.at<cv::Vec3f>(y, x);
            Eigen::Vector3d q = Eigen::Vector3d::Zero();
            for (int k = 0; k < 3; ++k) q += b[k] * (1e-3 * m.vertices.row(m.triangles(f, k)).transpose());
            q += cam.worldToCamera.translation();
            EXPECT_LT((q - d * z).norm(), 1e-5);
            ++checked;
        }
    EXPECT_GT(checked, 200);
}

TEST(Render, SphereDepthAndNormals) {
    const Eigen::Vector3d c(0.02, -0.01, 0.7);
    const double radius = 0.1;
    const RenderResult r = render(sphere(radius, c, 240, 120), Camera{});
    int checked = 0;
    double maxAngle = 0;
    for (int y = 0; y < 480; y += 4)
        for (int x = 0; x < 640; x += 4) {
            const Eigen::Vector3d d = Intrinsics::kinect().unproject(x, y, 1.0);
            // |t d - c| = r, nearest root.
            const double a = d.squaredNorm(), b = -2 * d.dot(c), cc = c.squaredNorm() - radius * radius;
            const double disc = b * b - 4 * a * cc;
            const double rayDist2 = c.squaredNorm() - std::pow(d.dot(c), 2) / a;
            if (rayDist2 > std::pow(0.95 * radius, 2)) continue;  // skip the silhouette band
            const double t = (-b - std::sqrt(disc)) / (2 * a);
            const Eigen::Vector3d p = t * d;
            ASSERT_GE(r.triangleId.at<int>(y, x), 0) << x << "," << y;
            EXPECT_NEAR(r.depth.at<float>(y, x), p.z(), 1e-4);
            const cv::Vec3f rn = r.normals.at<cv::Vec3f>(y, x);
            const Eigen::Vector3d nTrue = (p - c).normalized();
            maxAngle = std::max(maxAngle, std::acos(std::min(1.0, nTrue.dot(Eigen::Vector3d(rn[0], rn[1], rn[2])))));
            ++checked;
        }
    EXPECT_GT(checked, 800);
    EXPECT_LT(maxAngle * 180 / M_PI, 1.5);
    // Outside the disc: background.
    EXPECT_EQ(r.triangleId.at<int>(10, 10), -1);
    EXPECT_EQ(r.depth.at<float>(10, 10), 0.0f);
}

TEST(Render, VertexProjectsToTheCameraModelsPixel) {
    Camera cam;
    cam.worldToCamera = Pose(Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1, 0.1).normalized()));
    cam.worldToCamera.translation() = Eigen::Vector3d(0.1, -0.05, 0.9);
    // A world point (mm) that the camera sees at pixel (201, 143).
    const Eigen::Vector3d pc = cam.intrinsics.unproject(201, 143, 0.75);
    const Eigen::Vector3d pw = cam.worldToCamera.inverse() * pc;
    FaceMesh m;
    m.units = "mm";
    m.vertices.resize(3, 3);
    m.vertices.row(0) = 1000 * pw.transpose();
    m.vertices.row(1) = 1000 * (cam.worldToCamera.inverse() * cam.intrinsics.unproject(230, 143, 0.75)).transpose();
    m.vertices.row(2) = 1000 * (cam.worldToCamera.inverse() * cam.intrinsics.unproject(201, 170, 0.75)).transpose();
    m.triangles.resize(1, 3);
    m.triangles << 0, 1, 2;
    Eigen::Vector2d px;
    ASSERT_TRUE(cam.projectWorld(pw, px));
    EXPECT_NEAR(px.x(), 201, 1e-9);
    const RenderResult r = render(m, cam);
    EXPECT_EQ(r.triangleId.at<int>(143, 201), 0);
    EXPECT_NEAR(r.barycentric.at<cv::Vec3f>(143, 201)[0], 1.0, 1e-4);
    EXPECT_EQ(r.triangleId.at<int>(143, 200), -1);
    EXPECT_EQ(r.triangleId.at<int>(142, 201), -1);
    EXPECT_NEAR(r.depth.at<float>(143, 201), 0.75, 1e-6);
}

TEST(Render, LambertShadingIsExact) {
    RenderOptions o;
    o.specular = 0;
    o.ambient = 0.2;
    o.lights = {DirectionalLight{Eigen::Vector3d(0, 0, -1), 0.5}, DirectionalLight{Eigen::Vector3d(1, 0, -1), 0.3}};
    o.albedo = cv::Vec3d(0.4, 0.6, 0.8);
    const RenderResult r = render(square(1.0, 0.8), Camera{}, o);
    const double shade = 0.2 + 0.5 + 0.3 / std::sqrt(2.0);
    const cv::Vec3b px = r.rgb.at<cv::Vec3b>(200, 300);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(px[c], 255 * o.albedo[c] * shade, 1.0);
}

TEST(Render, HeightMapShadesLikeTheDisplacedSurface) {
    // Plane 0.2 m wide (200 mm per UV unit) with h = 20 mm * u: slope 0.1 toward the camera.
    RenderOptions o;
    o.lights = {DirectionalLight{Eigen::Vector3d(-1, 0, -1), 0.8}};
    o.specular = 0;
    o.heightMap = cv::Mat(64, 64, CV_32F);
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) o.heightMap.at<float>(y, x) = static_cast<float>(20.0 * (x + 0.5) / 64);
    const RenderResult bumped = render(square(0.1, 0.8), Camera{}, o);
    // The real displaced plane: z = 0.8 - 0.1 * (x + 0.1).
    FaceMesh tilted = square(0.1, 0.8);
    for (int i = 0; i < tilted.numVertices(); ++i) tilted.vertices(i, 2) -= 0.1 * (tilted.vertices(i, 0) + 0.1);
    RenderOptions plain = o;
    plain.heightMap = cv::Mat();
    const RenderResult truth = render(tilted, Camera{}, plain);
    const cv::Vec3b a = bumped.rgb.at<cv::Vec3b>(240, 330), b = truth.rgb.at<cv::Vec3b>(240, 330);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(a[c], b[c], 2);
    const RenderResult flat = render(square(0.1, 0.8), Camera{}, plain);
    EXPECT_GT(std::abs(int(a[2]) - int(flat.rgb.at<cv::Vec3b>(240, 330)[2])), 5);  // the bump is visible
    EXPECT_NEAR(bumped.depth.at<float>(240, 330), truth.depth.at<float>(240, 330), 2e-4);
}

TEST(Render, HeightShadingNormalsAreTheOnesTheRendererShades) {
    // a wavy height on the plane (furrows along v, 6 mm deep over 200 mm), one light, no ambient or
    // specular, white albedo: every pixel's grey is 255 max(0, n_s . l) of the buffer's normal
    RenderOptions o;
    const Eigen::Vector3d l = Eigen::Vector3d(-0.5, -0.3, -1.0).normalized();
    o.lights = {DirectionalLight{l, 1.0}};
    o.ambient = 0;
    o.specular = 0;
    o.albedo = cv::Vec3d(1, 1, 1);
    o.heightMap = cv::Mat(64, 64, CV_32F);
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) o.heightMap.at<float>(y, x) = static_cast<float>(-6.0 * std::pow(std::sin(0.3 * x), 2));
    const FaceMesh plane = square(0.1, 0.8, 4);
    const RenderResult r = render(plane, Camera{}, o);
    const cv::Mat ns = heightShadingNormals(plane, Camera{}, r, o.heightMap);
    ASSERT_EQ(ns.type(), CV_32FC3);
    int checked = 0, tilted = 0;
    double worst = 0;
    for (int y = 0; y < r.rgb.rows; y += 3)
        for (int x = 0; x < r.rgb.cols; x += 3) {
            if (r.triangleId.at<int>(y, x) < 0) {
                EXPECT_EQ(cv::norm(ns.at<cv::Vec3f>(y, x)), 0.0);
                continue;
            }
            const cv::Vec3f n = ns.at<cv::Vec3f>(y, x), v = r.normals.at<cv::Vec3f>(y, x);
            const double shade = std::max(0.0, n[0] * l.x() + n[1] * l.y() + n[2] * l.z());
            worst = std::max(worst, std::abs(r.rgb.at<cv::Vec3b>(y, x)[0] - 255.0 * shade));
            tilted += cv::norm(n - v) > 0.05;  // the buffer's vertex normal is the plane's
            ++checked;
        }
    ASSERT_GT(checked, 1000);
    EXPECT_LE(worst, 1.0);
    EXPECT_GT(tilted, checked / 4);
    FaceMesh noUv = plane;
    noUv.uvs.resize(0, 2);
    EXPECT_THROW(heightShadingNormals(noUv, Camera{}, r, o.heightMap), InvalidInputError);
    EXPECT_THROW(heightShadingNormals(plane, Camera{}, r, cv::Mat(4, 4, CV_8U)), InvalidInputError);
}

TEST(Render, OptionsAndErrors) {
    FaceMesh m = square(0.1, 0.8);
    m.units = "unknown";
    EXPECT_THROW(render(m, Camera{}), InvalidInputError);
    RenderOptions o;
    o.metresPerUnit = 1.0;
    EXPECT_NO_THROW(render(m, Camera{}, o));
    o.vertexColors = Eigen::MatrixX3d::Zero(2, 3);
    EXPECT_THROW(render(m, Camera{}, o), InvalidInputError);
    o.vertexColors.resize(0, 3);
    o.maskTriangles = {1, 0};
    const RenderResult r = render(m, Camera{}, o);
    int masked = cv::countNonZero(r.mask);
    EXPECT_GT(masked, 0);
    EXPECT_LT(masked, r.coveredPixels);
    // Back-face culling: the square seen from behind disappears.
    o.maskTriangles.clear();
    o.cullBackFaces = true;
    Camera behind;
    behind.worldToCamera = Pose(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()));
    behind.worldToCamera.translation() = Eigen::Vector3d(0, 0, 1.6);
    EXPECT_EQ(render(m, behind, o).coveredPixels, 0);
    o.cullBackFaces = false;
    EXPECT_GT(render(m, behind, o).coveredPixels, 0);
}

TEST(Render, KeptResultsAreNotOverwrittenByTheNextRender) {
    const RenderResult first = render(square(1.0, 0.8), Camera{});
    const RenderResult second = render(square(1.0, 0.5), Camera{});  // buffers recycled only when free
    EXPECT_NEAR(first.depth.at<float>(100, 100), 0.8, 1e-6);
    EXPECT_NEAR(second.depth.at<float>(100, 100), 0.5, 1e-6);
    cv::Mat keep = render(square(1.0, 0.7), Camera{}).depth;
    render(square(0.1, 0.6), Camera{});
    EXPECT_NEAR(keep.at<float>(5, 5), 0.7, 1e-6);
}

TEST(Render, PreviewHasTwoViews) {
    const cv::Mat p = renderPreview(sphere(10, Eigen::Vector3d(0, 0, 0), 40, 20));
    EXPECT_EQ(p.cols, 960);
    EXPECT_EQ(p.rows, 560);
    const cv::Vec3b centreL = p.at<cv::Vec3b>(280, 240), corner = p.at<cv::Vec3b>(5, 5);
    EXPECT_NE(centreL, corner);
}

// ---- noise model -----------------------------------------------------------

namespace {
void noiseStats(double z, double& mean, double& sd, double& valid) {
    cv::Mat depth(480, 640, CV_32F, cv::Scalar(z));
    // No normals: every pixel faces the camera (no incidence-angle term).
    const cv::Mat noisy = applyKinectNoise(depth, cv::Mat(), Intrinsics::kinect(), KinectNoiseOptions{}, 7);
    double s = 0, s2 = 0;
    int n = 0;
    for (int y = 0; y < 480; ++y)
        for (int x = 0; x < 640; ++x) {
            const float v = noisy.at<float>(y, x);
            if (v <= 0) continue;
            const double e = v - z;
            s += e, s2 += e * e, ++n;
        }
    mean = s / n;
    sd = std::sqrt(s2 / n - mean * mean);
    valid = double(n) / (640 * 480);
}
}  // namespace

TEST(KinectNoise, AxialSigmaMatchesNguyen2012AtTwoDistances) {
    EXPECT_NEAR(kinectAxialSigma(0.6, 0.0) * 1e3, 1.276, 1e-3);
    EXPECT_NEAR(kinectAxialSigma(1.0, 0.0) * 1e3, 1.884, 1e-3);
    EXPECT_NEAR(kinectQuantStep(1.0) * 1e3, 2.9, 1e-9);
    for (double z : {0.6, 1.0}) {
        double mean, sd, valid;
        noiseStats(z, mean, sd, valid);
        EXPECT_LT(std::abs(mean), 0.05e-3) << z;
        EXPECT_NEAR(sd, kinectAxialSigma(z, 0.0), 0.06 * kinectAxialSigma(z, 0.0)) << z;
        EXPECT_GT(valid, 0.99);
    }
}

TEST(KinectNoise, QuantizedToDisparitySteps) {
    cv::Mat depth(100, 100, CV_32F, cv::Scalar(1.0));
    KinectNoiseOptions o;
    const cv::Mat noisy = applyKinectNoise(depth, cv::Mat(), Intrinsics::kinect(), o, 3);
    const double k = o.quantStepMmAt1m * 1e-3;
    for (int i = 0; i < 100; ++i) {
        const double d = 1.0 / (k * noisy.at<float>(i, i));  // integer disparity
        EXPECT_NEAR(d, std::round(d), 1e-3);
    }
}

TEST(KinectNoise, DropoutsAndReproducibility) {
    cv::Mat depth(120, 160, CV_32F, cv::Scalar(0));
    depth(cv::Rect(40, 30, 80, 60)).setTo(0.7);
    cv::Mat normals(120, 160, CV_32FC3, cv::Scalar(0, 0, -1));
    // Right half of the patch at a grazing 85 degrees.
    normals(cv::Rect(80, 30, 40, 60)).setTo(cv::Scalar(std::sin(85 * M_PI / 180), 0, -std::cos(85 * M_PI / 180)));
    Intrinsics k = Intrinsics::kinect().scaled(0.25);
    const cv::Mat a = applyKinectNoise(depth, normals, k, {}, 11), b = applyKinectNoise(depth, normals, k, {}, 11),
                  c = applyKinectNoise(depth, normals, k, {}, 12);
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
    EXPECT_GT(cv::norm(a, c, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::countNonZero(a(cv::Rect(82, 32, 36, 56))), 0);        // grazing: all dropped
    EXPECT_EQ(cv::countNonZero(a(cv::Rect(42, 32, 36, 56))), 36 * 56);  // frontal interior: all kept
    const int edgeKept = cv::countNonZero(a(cv::Rect(40, 31, 1, 58)));  // silhouette column
    EXPECT_LT(edgeKept, 58);
    EXPECT_GT(edgeKept, 5);
    EXPECT_EQ(cv::countNonZero(a(cv::Rect(0, 0, 30, 30))), 0);          // background stays invalid
}

TEST(KinectNoise, RgbExposureAndNoise) {
    cv::Mat img(100, 100, CV_8UC3, cv::Scalar(100, 150, 200));
    RgbNoiseOptions o;
    o.exposure = 0.5;
    o.sigma = 2.0;
    const cv::Mat n = applyRgbNoise(img, o, 5);
    cv::Scalar mean, sd;
    cv::meanStdDev(n, mean, sd);
    EXPECT_NEAR(mean[0], 50, 0.3);
    EXPECT_NEAR(mean[2], 100, 0.3);
    EXPECT_NEAR(sd[1], 2.0, 0.2);
    EXPECT_THROW(applyRgbNoise(cv::Mat(4, 4, CV_32F), o, 1), InvalidInputError);
}

// The shared height colour map: grey at 0, blue at -range (furrow), red at +range and
// beyond (ridge, saturated), NaN drawn as 0; bad input refused.
TEST(HeightColours, GreyBlueRedAndSaturation) {
    cv::Mat h = (cv::Mat_<float>(1, 5) << 0.f, -0.2f, 0.2f, 0.8f, std::numeric_limits<float>::quiet_NaN());
    const cv::Mat c = heightColours(h, 0.2);
    ASSERT_EQ(c.type(), CV_8UC3);
    EXPECT_EQ(c.at<cv::Vec3b>(0, 0), cv::Vec3b(200, 200, 200));
    EXPECT_EQ(c.at<cv::Vec3b>(0, 1), cv::Vec3b(160, 40, 10));
    EXPECT_EQ(c.at<cv::Vec3b>(0, 2), cv::Vec3b(20, 30, 200));
    EXPECT_EQ(c.at<cv::Vec3b>(0, 3), cv::Vec3b(20, 30, 200));
    EXPECT_EQ(c.at<cv::Vec3b>(0, 4), cv::Vec3b(200, 200, 200));
    const cv::Mat half = heightColours(cv::Mat(1, 1, CV_32F, cv::Scalar(-0.1)), 0.2);
    EXPECT_EQ(half.at<cv::Vec3b>(0, 0), cv::Vec3b(180, 120, 105));
    EXPECT_THROW(heightColours(cv::Mat(2, 2, CV_8U, cv::Scalar(0)), 1.0), InvalidInputError);
    EXPECT_THROW(heightColours(h, 0.0), InvalidInputError);
}
