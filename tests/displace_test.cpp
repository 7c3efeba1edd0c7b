// Tests of the displace module (paper 3.3, "Wrinkle geometry generation") and the
// wrinkle-synth pipeline on a face-lab round trip.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "displace_fixtures.hpp"
#include "test_support.hpp"
#include "wrinkle/displace/wrinkle_displacement.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/geometry/mesh_adjacency.hpp"
#include "wrinkle/geometry/uv_raster.hpp"
#include "wrinkle/exemplar/exemplar_extract.hpp"
#include "wrinkle/facelab/evaluation.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/mesh_io.hpp"
#include <opencv2/imgcodecs.hpp>

using namespace wrinkle;

namespace {

// A 40 x 40 mm... plane at z = 300 mm facing the camera (normal -z), mm units, UVs over [0,1].
FaceMesh plane(int n = 41, double spacing = 2.0, double z = 300.0, double x0 = -40.0, double y0 = -40.0) {
    FaceMesh m;
    m.units = "mm";
    m.vertices.resize(n * n, 3);
    m.uvs.resize(n * n, 2);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            m.vertices.row(j * n + i) << x0 + i * spacing, y0 + j * spacing, z;
            m.uvs.row(j * n + i) << double(i) / (n - 1), 1.0 - double(j) / (n - 1);
        }
    m.triangles.resize(2 * (n - 1) * (n - 1), 3);
    int f = 0;
    for (int j = 0; j + 1 < n; ++j)
        for (int i = 0; i + 1 < n; ++i) {
            const int a = j * n + i, b = a + 1, c = a + n, d = c + 1;
            m.triangles.row(f++) << a, c, b;
            m.triangles.row(f++) << b, c, d;
        }
    m.uvTriangles = m.triangles;
    return m;
}

Camera camera200() {
    Camera c;
    c.intrinsics.width = c.intrinsics.height = 200;
    c.intrinsics.fx = c.intrinsics.fy = 500;
    c.intrinsics.cx = 99.37;  // off the half-pixel grid, so nearest-pixel tests are unambiguous
    c.intrinsics.cy = 99.61;
    return c;  // 0.6 mm per pixel at 300 mm
}

// A horizontal furrow along image row 100: h = -0.5 exp(-((y-100)/3)^2) mm, mask on the row for x in [50, 150].
void furrow(cv::Mat& h, cv::Mat& mask, int size = 200) {
    h.create(size, size, CV_32F);
    mask = cv::Mat::zeros(size, size, CV_8U);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) h.at<float>(y, x) = float(-0.5 * std::exp(-std::pow((y - size / 2) / 3.0, 2)));
    cv::line(mask, {size / 4, size / 2}, {3 * size / 4, size / 2}, 255);
}

DisplaceOptions noSmoothing() {
    DisplaceOptions o;
    o.smoothing.iterations = 0;
    o.borderTaperPx = 0;
    return o;
}

}  // namespace

TEST(Displace, SampleBilinearIsExactOnLinearImages) {
    cv::Mat img(5, 7, CV_32F);
    for (int y = 0; y < 5; ++y)
        for (int x = 0; x < 7; ++x) img.at<float>(y, x) = float(2 * x + 3 * y);
    EXPECT_NEAR(sampleBilinear(img, 2.25, 1.5), 2 * 2.25 + 3 * 1.5, 1e-5);
    EXPECT_NEAR(sampleBilinear(img, 6.0, 4.0), 24.0, 1e-5);
    EXPECT_TRUE(std::isnan(sampleBilinear(img, -0.6, 1.0)));
    EXPECT_TRUE(std::isnan(sampleBilinear(img, 1.0, 4.6)));
}

TEST(Displace, CameraMappingProjectsVertices) {
    const FaceMesh m = plane();
    const auto px = mapVertices(m, ImageMapping::throughCamera(camera200()), {200, 200}, 1.0);
    for (int v : {0, 20, 840, 1680}) {
        const Eigen::Vector3d p = m.vertices.row(v);
        EXPECT_NEAR(px[v].x(), 500 * p.x() / 300 + 99.37, 1e-9);
        EXPECT_NEAR(px[v].y(), 500 * p.y() / 300 + 99.61, 1e-9);
    }
}

TEST(Displace, DisplacesAlongNormalsByTheSampledHeightOnlyInTheNeighbourhood) {
    const FaceMesh m = plane();
    cv::Mat h, mask;
    furrow(h, mask);
    DisplaceOptions o = noSmoothing();
    o.maxRefineIterations = 8;
    const DisplaceResult r = displaceWrinkles(m, h, mask, ImageMapping::throughCamera(camera200()), o);
    // original vertices kept in order, new ones after them
    ASSERT_GT(r.addedVertices, 0);
    EXPECT_EQ(r.mesh.numVertices(), m.numVertices() + r.addedVertices);
    EXPECT_EQ(r.refined.vertices.topRows(m.numVertices()), m.vertices);
    EXPECT_TRUE(r.mesh.hasUvs());
    // diagonals of 4.7 px need three rounds to get below 1 px; the closure's neighbours may need one more
    EXPECT_GE(r.refineIterations, 3);
    EXPECT_LT(r.refineIterations, o.maxRefineIterations);
    cv::Mat hood;
    cv::dilate(mask, hood, cv::getStructuringElement(cv::MORPH_ELLIPSE, {11, 11}));
    int inside = 0;
    for (int v = 0; v < r.mesh.numVertices(); ++v) {
        const Eigen::Vector3d p0 = r.refined.vertices.row(v), p1 = r.mesh.vertices.row(v);
        const double u = 500 * p0.x() / 300 + 99.37, w = 500 * p0.y() / 300 + 99.61;
        const bool in = hood.at<uchar>(int(std::lround(w)), int(std::lround(u))) != 0;
        ASSERT_EQ(bool(r.inNeighbourhood[v]), in) << v;
        const double expect = in ? sampleBilinear(h, u, w) : 0.0;
        EXPECT_NEAR(r.displacementMm[v], expect, 1e-9);
        // normal is -z, a furrow (h < 0) moves away from the camera
        EXPECT_NEAR(p1.z() - p0.z(), -expect, 1e-9);
        EXPECT_NEAR(p1.x(), p0.x(), 1e-12);
        inside += in;
    }
    EXPECT_EQ(inside, r.displacedVertices);
    EXPECT_GT(inside, 100);
    EXPECT_NEAR(r.maxDisplacementMm, 0.5, 0.01);
    EXPECT_EQ(r.maxOutsideMm, 0.0);
    // refined faces inside the neighbourhood span at most targetEdgePx
    const auto px = mapVertices(r.refined, ImageMapping::throughCamera(camera200()), {200, 200}, 1.0);
    for (int f = 0; f < r.refined.numTriangles(); ++f) {
        bool all = true;
        double longest = 0;
        for (int k = 0; k < 3; ++k) {
            const int a = r.refined.triangles(f, k), b = r.refined.triangles(f, (k + 1) % 3);
            all = all && r.inNeighbourhood[a];
            longest = std::max(longest, (px[a] - px[b]).norm());
        }
        if (all) {
            EXPECT_LE(longest, 1.0 + 1e-9);
        }
    }
}

TEST(Displace, SmoothingIsRestrictedFeatheredAndReported) {
    const FaceMesh m = plane();
    cv::Mat h, mask;
    furrow(h, mask);
    cv::Mat noisy = h.clone();
    cv::Mat noise(h.size(), CV_32F);
    cv::randn(noise, 0.0, 0.05);
    noisy += noise;
    DisplaceOptions o;
    o.smoothing.iterations = 3;
    const DisplaceResult r0 = displaceWrinkles(m, noisy, mask, ImageMapping::throughCamera(camera200()), o);
    EXPECT_EQ(r0.maxOutsideMm, 0.0);  // default: restricted, nothing outside moves
    EXPECT_LT(r0.roughnessAfterMm, 0.7 * r0.roughnessBeforeMm);
    o.featherRings = 2;
    const DisplaceResult r = displaceWrinkles(m, noisy, mask, ImageMapping::throughCamera(camera200()), o);
    EXPECT_GT(r.maxOutsideMm, 0.0);
    EXPECT_GT(r.smoothMaxChangeMm, 0.0);
    EXPECT_LT(r.roughnessAfterMm, 0.7 * r.roughnessBeforeMm);
    // feathering moves only the rings next to the neighbourhood, and by little
    EXPECT_LT(r.maxOutsideMm, 0.1);
    const auto nb = vertexNeighbours(r.mesh.triangles, r.mesh.numVertices());
    std::vector<bool> seed(r.inNeighbourhood.begin(), r.inNeighbourhood.end());
    const auto ring = ringDistance(nb, seed, 10);
    for (int v = 0; v < r.mesh.numVertices(); ++v)
        if (ring[v] > o.featherRings) {
            EXPECT_EQ((r.mesh.vertices.row(v) - r.refined.vertices.row(v)).norm(), 0.0) << v;
        }
    // the face shape itself is not smoothed away: undisplaced plane stays flat
    EXPECT_NEAR(r.mesh.vertices(0, 2), 300.0, 1e-12);
}

TEST(Displace, UvMappingSamplesTextureSpaceHeights) {
    const FaceMesh m = plane(21, 4.0);
    cv::Mat h(64, 64, CV_32F);
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) h.at<float>(y, x) = float(0.01 * x - 0.02 * y);
    DisplaceOptions o = noSmoothing();
    o.refine = false;
    const DisplaceResult r = displaceWrinkles(m, h, cv::Mat(), ImageMapping::throughUv(), o);
    ASSERT_EQ(r.addedVertices, 0);
    for (int v = 0; v < m.numVertices(); ++v) {
        const Eigen::Vector2d t = uvToTexel(m.uvs.row(v).transpose(), 64, 64);
        const double expect = 0.01 * std::clamp(t.x(), 0.0, 63.0) - 0.02 * std::clamp(t.y(), 0.0, 63.0);
        EXPECT_NEAR(r.displacementMm[v], expect, 1e-5) << v;
    }
    // refinement in texture space: 64 texels over 20 edges = 3.2 texels per edge, 4.5 on the diagonals -> 3 rounds
    o.refine = true;
    const DisplaceResult rr = displaceWrinkles(m, h, cv::Mat(), ImageMapping::throughUv(), o);
    EXPECT_EQ(rr.refineIterations, 3);
    EXPECT_GT(rr.addedVertices, 10 * m.numVertices());
}

TEST(Displace, OccludedVerticesTakeNoHeight) {
    // back plane at 300 mm, a smaller front plane at 250 mm hiding its centre
    FaceMesh back = plane(41, 2.0, 300.0), front = plane(11, 2.0, 250.0, -10.0, -10.0);
    FaceMesh both = back;
    both.vertices.conservativeResize(back.numVertices() + front.numVertices(), 3);
    both.vertices.bottomRows(front.numVertices()) = front.vertices;
    both.triangles.conservativeResize(back.numTriangles() + front.numTriangles(), 3);
    both.triangles.bottomRows(front.numTriangles()) = front.triangles.array() + back.numVertices();
    both.uvs.resize(0, 2);
    both.uvTriangles.resize(0, 3);
    const cv::Mat h(200, 200, CV_32F, cv::Scalar(-0.2));
    DisplaceOptions o = noSmoothing();
    o.refine = false;
    const DisplaceResult r = displaceWrinkles(both, h, cv::Mat(), ImageMapping::throughCamera(camera200()), o);
    EXPECT_GT(r.occludedVertices, 20);
    int hiddenChecked = 0;
    for (int v = 0; v < back.numVertices(); ++v) {
        const Eigen::Vector3d p = back.vertices.row(v);
        // strictly behind the front plane's silhouette (|x|, |y| < 10 mm at 250 mm -> < 12 mm at 300 mm)
        if (std::abs(p.x()) < 10 && std::abs(p.y()) < 10) {
            EXPECT_EQ(r.displacementMm[v], 0.0) << v;
            EXPECT_FALSE(r.inNeighbourhood[v]);
            ++hiddenChecked;
        } else if (std::abs(p.x()) > 14 || std::abs(p.y()) > 14) {
            EXPECT_NEAR(r.displacementMm[v], -0.2, 1e-6) << v;
        }
    }
    EXPECT_GT(hiddenChecked, 10);
    for (int v = back.numVertices(); v < both.numVertices(); ++v) EXPECT_NEAR(r.displacementMm[v], -0.2, 1e-6);
}

TEST(Displace, BadInputGivesClearErrors) {
    const FaceMesh m = plane(11, 4.0);
    const cv::Mat h(100, 100, CV_32F, cv::Scalar(0));
    try {
        displaceWrinkles(m, h, cv::Mat(), ImageMapping::throughCamera(camera200()));
        FAIL() << "size mismatch accepted";
    } catch (const InvalidInputError& e) {
        EXPECT_NE(std::string(e.what()).find("100x100 but the camera is 200x200"), std::string::npos) << e.what();
    }
    FaceMesh noUv = m;
    noUv.uvs.resize(0, 2);
    noUv.uvTriangles.resize(0, 3);
    try {
        displaceWrinkles(noUv, h, cv::Mat(), ImageMapping::throughUv());
        FAIL() << "mesh without UVs accepted";
    } catch (const InvalidInputError& e) {
        EXPECT_NE(std::string(e.what()).find("no UVs"), std::string::npos) << e.what();
    }
    cv::Mat nan = h.clone();
    nan.at<float>(3, 3) = NAN;
    EXPECT_THROW(displaceWrinkles(m, nan, cv::Mat(), ImageMapping::throughUv()), InvalidInputError);
    FaceMesh unknown = m;
    unknown.units = "unknown";
    EXPECT_THROW(displaceWrinkles(unknown, h, cv::Mat(), ImageMapping::throughUv()), InvalidInputError);
    DisplaceOptions o;
    o.mmPerUnit = 10;  // explicit scale makes unknown units fine: heights in mm -> cm units
    const cv::Mat h1(100, 100, CV_32F, cv::Scalar(1.0));
    o.refine = false;
    o.smoothing.iterations = 0;
    const DisplaceResult r = displaceWrinkles(unknown, h1, cv::Mat(), ImageMapping::throughUv(), o);
    EXPECT_NEAR(std::abs(r.mesh.vertices(60, 2) - m.vertices(60, 2)), 0.1, 1e-12);
    EXPECT_THROW(displaceWrinkles(m, h, cv::Mat(50, 50, CV_8U), ImageMapping::throughUv()), InvalidInputError);
}

// Face-lab round trip: render a built-in face with known wrinkles, run the whole
// pipeline on the photo with the wrinkle-free mesh and the camera, compare with
// the true wrinkled surface.
TEST(WrinkleSynthPipeline, FaceLabRoundTrip) {
    const test::FaceLabCase fc = test::makeFaceLabCase();
    const WrinkleSynthOptions opt = test::faceLabOptions();
    const WrinkleSynthResult r = runWrinkleSynth(fc.input, opt);
    std::cout << r.report() << "\n";
    ASSERT_FALSE(r.detect.regions.empty()) << r.detect.report();
    const test::RoundTripScore s = test::scoreRoundTrip(fc, r);
    std::cout << "per-region light: " << s.report() << "\n";
    EXPECT_GT(r.displace.addedVertices, 0);
    EXPECT_GT(s.vertices, 500);
    // Issue target 0.7. Measured 0.76 (was 0.54 before each region was tiled, flattened onto
    // its tangent plane and the face outline excluded; tests/bench/wrinkle_synth_bench's
    // loss chain has the steps).
    EXPECT_GE(s.correlation, 0.7);
    // the crow's feet at the side of the face are foreshortened about 2x; forehead tiles see different lights
    double most = 0;
    for (const auto& g : r.regions) most = std::max(most, g.flattened ? g.foreshortening : 0.0);
    EXPECT_GT(most, 1.5);
    EXPECT_GT(r.regions.size(), r.detect.regions.size());
    EXPECT_LT(s.meanDistanceMm, 0.9 * s.baselineMeanMm);  // closer to the truth than the wrinkle-free mesh
    EXPECT_LT(s.p95DistanceMm, 0.9 * s.baselineP95Mm);
    EXPECT_LE(r.displace.maxOutsideMm, 0.1);
    EXPECT_LE(s.maxOutsideMm, 0.1);
    // the light seen in each region's own frame beats one light for the whole face
    WrinkleSynthOptions global = opt;
    global.light = LightMode::Global;
    const test::RoundTripScore g = test::scoreRoundTrip(fc, runWrinkleSynth(fc.input, global));
    std::cout << "global light:     " << g.report() << "\n";
    EXPECT_GT(s.correlation, g.correlation + 0.05);
}

// A known light and a given wrinkle mask replace the estimate and the detected lines;
// a mask of the wrong size is a clear error.
TEST(WrinkleSynthPipeline, KnownLightAndGivenWrinkleMask) {
    const test::FaceLabCase fc = test::makeFaceLabCase();
    WrinkleSynthOptions opt = test::faceLabOptions();
    opt.knownLight = true;
    const RenderOptions renderDefaults;  // the face-lab photo's light
    opt.cameraLight.direction = renderDefaults.lights.front().towardLight.normalized();
    opt.cameraLight.ambient = renderDefaults.ambient / (renderDefaults.ambient + renderDefaults.lights.front().intensity);
    WrinkleSynthInput in = fc.input;
    const RenderResult clean = render(in.mesh, in.mapping.camera, RenderOptions{});
    cv::Mat field;
    fc.field.mask.convertTo(field, CV_32F);
    in.wrinkleMask = heightInImage(in.mesh, clean, field) > 127;
    const WrinkleSynthResult r = runWrinkleSynth(in, opt);
    EXPECT_EQ(r.light.method, "given");
    EXPECT_EQ(cv::countNonZero(r.lineMask != in.wrinkleMask), 0);
    EXPECT_EQ(cv::countNonZero(in.wrinkleMask & (r.heightMm == 0)), 0) << "every mask pixel synthesized";
    const test::RoundTripScore s = test::scoreRoundTrip(fc, r);
    std::cout << "known light, true mask: " << s.report() << "\n";
    EXPECT_GE(s.correlation, 0.7);
    in.wrinkleMask = cv::Mat::zeros(10, 10, CV_8U);
    EXPECT_THROW(runWrinkleSynth(in, opt), InvalidInputError);
}

// Photo smoothing (photoSmoothMm) band-limits the gradients the exemplars are matched
// to: the synthesized height loses fine detail (the face lab's furrows are fine, so its
// score drops: wrinkle_synth_bench measures 0.770 -> 0.691 at 0.5 mm, 0.467 at 1 mm); out-of-range
// values are refused.
TEST(WrinkleSynthPipeline, PhotoSmoothingBandLimitsTheSynthesizedHeight) {
    const test::FaceLabCase fc = test::makeFaceLabCase();
    WrinkleSynthOptions opt = test::faceLabOptions();
    const WrinkleSynthResult plain = runWrinkleSynth(fc.input, opt);
    opt.photoSmoothMm = 1.0;
    const cv::Mat photoBefore = fc.input.image.clone();
    const WrinkleSynthResult smooth = runWrinkleSynth(fc.input, opt);
    EXPECT_EQ(cv::norm(photoBefore, fc.input.image, cv::NORM_INF), 0.0) << "the caller's photo was changed";
    EXPECT_EQ(smooth.light.light.direction, plain.light.light.direction) << "the light is estimated from the photo as it is";
    ASSERT_EQ(cv::countNonZero(plain.heightMm != 0), cv::countNonZero(smooth.heightMm != 0)) << "same regions";
    // fine detail = height minus its 1.5 px blur, over the synthesized pixels
    auto fineRms = [](const cv::Mat& h) {
        cv::Mat b;
        cv::GaussianBlur(h, b, cv::Size(), 1.5);
        const cv::Mat d = h - b;
        return std::sqrt(cv::mean(d.mul(d), h != 0)[0]);
    };
    std::cout << "fine-detail RMS: plain " << fineRms(plain.heightMm) << " mm, smoothed photo " << fineRms(smooth.heightMm)
              << " mm\n";
    EXPECT_LT(fineRms(smooth.heightMm), 0.8 * fineRms(plain.heightMm));
    EXPECT_LE(smooth.displace.maxOutsideMm, 0.1);
    for (const double bad : {-1.0, 25.0, std::nan("")}) {
        opt.photoSmoothMm = bad;
        EXPECT_THROW(runWrinkleSynth(fc.input, opt), InvalidInputError) << bad;
    }
}

// Smoothing along the photo's lines (photoAlongMm, synth/line_directions.hpp) keeps the
// furrows' profile across their lines: the synthesized height keeps more of its fine detail
// than under an isotropic smoothing of the same sigma; the caller's photo is left as it is
// (the smoothing works on a copy of the neighbourhood's box); out-of-range values are refused.
TEST(WrinkleSynthPipeline, PhotoSmoothingAlongTheLinesKeepsTheFurrowsProfile) {
    const test::FaceLabCase fc = test::makeFaceLabCase();
    WrinkleSynthOptions opt = test::faceLabOptions();
    opt.photoAlongMm = 1.5;
    opt.photoSmoothMm = 0;
    const cv::Mat photoBefore = fc.input.image.clone();
    const WrinkleSynthResult along = runWrinkleSynth(fc.input, opt);
    EXPECT_EQ(cv::norm(photoBefore, fc.input.image, cv::NORM_INF), 0.0) << "the caller's photo was changed";
    opt.photoAlongMm = 0;
    opt.photoSmoothMm = 1.5;
    const WrinkleSynthResult iso = runWrinkleSynth(fc.input, opt);
    ASSERT_EQ(cv::countNonZero(along.heightMm != 0), cv::countNonZero(iso.heightMm != 0)) << "same regions";
    auto fineRms = [](const cv::Mat& h) {
        cv::Mat b;
        cv::GaussianBlur(h, b, cv::Size(), 1.5);
        const cv::Mat d = h - b;
        return std::sqrt(cv::mean(d.mul(d), h != 0)[0]);
    };
    std::cout << "fine-detail RMS: along the lines " << fineRms(along.heightMm) << " mm, isotropic " << fineRms(iso.heightMm)
              << " mm\n";
    EXPECT_GT(fineRms(along.heightMm), 1.25 * fineRms(iso.heightMm));
    const test::RoundTripScore sa = test::scoreRoundTrip(fc, along), si = test::scoreRoundTrip(fc, iso);
    std::cout << "along the lines: " << sa.report() << "\nisotropic:       " << si.report() << "\n";
    EXPECT_GT(sa.correlation, si.correlation);
    for (const double bad : {-1.0, 25.0, std::nan("")}) {
        opt.photoAlongMm = bad;
        EXPECT_THROW(runWrinkleSynth(fc.input, opt), InvalidInputError) << bad;
    }
}

// The depth-scale stage reads its own highlight removal, with the local skin colour
// (depthSkinColourPx); the light estimate and the synthesis keep the one-colour removal. On the
// face-lab photo with a reddish-to-yellowish albedo ramp across the face and a white highlight on
// the forehead: the light and the synthesized regions' lights are the same as with
// depthSkinColourPx 0 (the local colour everywhere moves the light), the height differs.
TEST(WrinkleSynthPipeline, OnlyTheDepthStageReadsTheLocalSkinColourRemoval) {
    test::FaceLabCase fc = test::makeFaceLabCase();
    cv::Mat img = fc.input.image.clone();
    const double cx = 0.5 * img.cols, cy = 0.3 * img.rows, r = 0.08 * img.cols;
    for (int y = 0; y < img.rows; ++y)
        for (int x = 0; x < img.cols; ++x) {
            cv::Vec3b& p = img.at<cv::Vec3b>(y, x);
            const double t = double(x) / img.cols, hl = 60.0 * std::exp(-((x - cx) * (x - cx) + (y - cy) * (y - cy)) / (2 * r * r));
            p[1] = cv::saturate_cast<uchar>(p[1] * (0.8 + 0.4 * t) + hl);  // green rises left to right
            p[0] = cv::saturate_cast<uchar>(p[0] + hl);
            p[2] = cv::saturate_cast<uchar>(p[2] + hl);
        }
    fc.input.image = img;
    WrinkleSynthOptions opt = test::faceLabOptions();
    opt.specular.localSkinPx = 0;
    opt.depthSkinColourPx = 0;
    const WrinkleSynthResult global = runWrinkleSynth(fc.input, opt);
    opt.depthSkinColourPx = 15;
    const WrinkleSynthResult depthOnly = runWrinkleSynth(fc.input, opt);
    opt.specular.localSkinPx = 15;
    const WrinkleSynthResult everywhere = runWrinkleSynth(fc.input, opt);
    ASSERT_FALSE(global.detect.regions.empty());
    ASSERT_EQ(global.regions.size(), depthOnly.regions.size());
    EXPECT_EQ(global.light.light.direction, depthOnly.light.light.direction) << "the light reads the one-colour removal";
    for (size_t i = 0; i < global.regions.size(); ++i) {
        EXPECT_EQ(global.regions[i].box, depthOnly.regions[i].box);
        EXPECT_EQ(global.regions[i].light.direction, depthOnly.regions[i].light.direction) << "region " << i;
    }
    const double moved = (everywhere.light.light.direction - global.light.light.direction).norm();
    const double changed = cv::norm(global.heightMm, depthOnly.heightMm, cv::NORM_INF);
    std::cout << "light moved by the local colour everywhere " << moved << ", height changed by the depth stage's "
              << changed << " mm\n";
    EXPECT_GT(moved, 1e-6) << "the local colour changes the photo the light is estimated from";
    EXPECT_GT(changed, 1e-4) << "the depth stage reads the local-colour removal";
    for (const double bad : {-1.0, 1000.0, std::nan("")}) {
        opt.depthSkinColourPx = bad;
        EXPECT_THROW(runWrinkleSynth(fc.input, opt), InvalidInputError) << bad;
    }
}

// Real data: a Lee Perry-Smith exemplar set (exemplar module, displacement-map route)
// and the Biden portrait on the built-in face with a camera fitted to dlib's landmarks.
// Writes the outputs (with preview.png) to $TMPDIR/wrinkle_test_biden_<pid>/.
TEST(RealData, BidenOnTheBuiltinFaceWithLeePerrySmithExemplars) {
    WRINKLE_REQUIRE_DATA("leeperrysmith");
    if (!std::filesystem::is_regular_file(data + "/photos/biden.jpg")) GTEST_SKIP() << "photos/biden.jpg missing";
    if (!std::filesystem::is_regular_file(defaultLandmarkModelPath())) GTEST_SKIP() << "dlib landmark model missing";
    const std::string lps = data + "/leeperrysmith/";
    ExemplarSource src;
    src.detail = readMesh(lps + "LeePerrySmith.obj");
    src.texture = readColorImage(lps + "Map-COL.jpg");
    src.displacement = cv::imread(lps + "Infinite-Level_02_Disp_NoSmoothUV-4096.jpg", cv::IMREAD_GRAYSCALE);
    ExemplarExtractOptions eo;
    eo.resolution = 1024;
    eo.mmPerUnit = 340.0;             // measured: 0.45 units ear to ear (about 15.5 cm)
    eo.displacement.scaleMm = 10.0;   // undocumented map scale: furrows of a few tenths of a mm
    eo.threads = 2;
    const ExemplarExtractResult ex = extractExemplars(src, eo);
    std::cout << ex.report() << "\n";
    ASSERT_EQ(ex.set.size(), 6);

    WrinkleSynthInput in;
    in.name = "biden.jpg";
    in.image = readColorImage(data + "/photos/biden.jpg");
    const Rig rig = builtinNeutralFace();  // about 12k vertices
    in.mesh = rig.neutral;
    in.landmarkVertices = rig.landmarkVertices;
    DlibLandmarkDetector det;
    in.landmarks = det.detect(in.image);
    ASSERT_TRUE(in.landmarks.found()) << in.landmarks.reason;
    double rms = 0;
    const Camera cam = fitCameraToLandmarks(in.mesh, in.landmarkVertices, in.landmarks, in.image.size(), 0.001, 0, &rms);
    std::cout << "camera fit: reprojection RMS " << rms << " px, translation " << cam.worldToCamera.translation().transpose()
              << ", rotation\n" << cam.worldToCamera.linear() << "\n";
    {
        RenderOptions ro;
        const RenderResult rr = render(in.mesh, cam, ro);
        std::cout << "fitted render: " << rr.report() << "\n";
    }
    in.mapping = ImageMapping::throughCamera(cam);
    in.exemplars = ex.set;
    WrinkleSynthOptions o;
    o.synth.threads = 2;
    const WrinkleSynthResult r = runWrinkleSynth(in, o);
    std::cout << r.report() << "\n";
    const auto dir = test::tempDir("biden");
    WrinkleSynthOutputOptions oo;
    oo.preview = true;
    saveWrinkleSynthOutputs(r, in, dir.string(), oo);
    std::cout << "outputs in " << dir.string() << "\n";
    EXPECT_LT(rms, 40.0);
    // forehead: regions above the brows (landmarks 17..26) carry displaced vertices
    float browY = 1e9f;
    for (int i = 17; i <= 26; ++i) browY = std::min(browY, in.landmarks.points[i].y);
    int forehead = 0;
    for (const auto& g : r.detect.regions) forehead += g.box.y + g.box.height / 2 < browY;
    EXPECT_GE(forehead, 1) << r.detect.report();
    EXPECT_GT(r.displace.displacedVertices, 100);
    EXPECT_GT(r.displace.maxHeightMm, 0.05);
    EXPECT_LE(r.displace.maxOutsideMm, 0.1);
}
