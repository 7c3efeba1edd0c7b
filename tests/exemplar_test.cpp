// Exemplar extraction (paper 3.1) against exact ground truth on the synthetic
// sheet, rotation equivariance of gradients, the exemplar set output, the CLI,
// and the Lee Perry-Smith scan (skips without ../shared/data).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "synthetic_sheet.hpp"
#include "test_support.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/exemplar/exemplar_crop.hpp"
#include "wrinkle/exemplar/exemplar_extract.hpp"
#include "wrinkle/exemplar/height_bake.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/io/mesh_io.hpp"
#include "wrinkle/synth/gradient.hpp"

using namespace wrinkle;

namespace {
constexpr int kRes = 512;

// Valid texels away from the sheet's border (registration is least constrained there).
cv::Mat interior(const cv::Mat& mask, int marginPx) {
    cv::Mat m = mask.clone();
    cv::erode(m, m, cv::Mat(), cv::Point(-1, -1), marginPx, cv::BORDER_CONSTANT, cv::Scalar(0));
    return m;
}
}  // namespace

TEST(HeightBake, GivenSmoothFaceRecoversTheExactHeight) {
    const auto s = test::makeSyntheticSheet(0.25);
    HeightBakeOptions o;
    o.width = o.height = kRes;
    const auto hb = bakeHeight(s.detail, s.expression, o);
    EXPECT_EQ(hb.validTexels, kRes * kRes);
    const auto [rmse, corr] = test::rmseAndCorrelation(hb.heightMm, test::syntheticTruth(kRes, kRes), hb.mask);
    std::printf("%s\n  given smooth: rmse %.4f mm (%.2f %% of depth range %.3f mm), correlation %.4f\n",
                hb.report().c_str(), rmse, 100 * rmse / s.depthRange, s.depthRange, corr);
    EXPECT_LT(rmse, 0.02 * s.depthRange);
    EXPECT_GT(corr, 0.99);
    // Pitch of the UV map: 60 mm over 512 texels along x, 40 mm along y (before the bend/stretch).
    const TexelPitch p = texelPitch(s.neutral, hb.raster, 1.0);
    const Eigen::Vector2d pxy = p.medianXY();
    EXPECT_NEAR(pxy.x(), 60.0 / kRes, 0.01 * 60.0 / kRes * 5);  // the bend lengthens x by < 5 %
    EXPECT_NEAR(pxy.y(), 40.0 / kRes, 1e-6);
}

TEST(ExemplarExtract, RegisteredNeutralRecoversHeightWithinFivePercent) {
    const auto s = test::makeSyntheticSheet(0.25);
    ExemplarSource src;
    src.detail = s.detail;
    src.neutral = s.neutral;
    src.texture = test::syntheticTexture(kRes, kRes);
    ExemplarExtractOptions o;
    o.resolution = kRes;
    o.registration.clusters = 48;
    o.registration.iterations = 40;
    o.crops = {{"middle", cv::Rect2d(64, 96, 384, 320), false}};
    const auto r = extractExemplars(src, o);
    std::printf("%s\n%s\n", r.report().c_str(), r.registration.report().c_str());
    const cv::Mat m = interior(r.uv.mask, 24);
    const auto [rmse, corr] = test::rmseAndCorrelation(r.uv.h, test::syntheticTruth(kRes, kRes), m);
    std::printf("  registered neutral: rmse %.4f mm = %.2f %% of the depth range %.3f mm, correlation %.4f\n", rmse,
                100 * rmse / s.depthRange, s.depthRange, corr);
    EXPECT_EQ(r.route, SmoothRoute::Registered);
    EXPECT_LE(rmse, 0.05 * s.depthRange);
    EXPECT_GT(corr, 0.97);
    ASSERT_EQ(r.set.size(), 6);
}

TEST(ExemplarExtract, LaplacianRouteFindsTheFurrows) {
    const auto s = test::makeSyntheticSheet(0.5);
    ExemplarSource src;
    src.detail = s.detail;
    src.texture = test::syntheticTexture(256, 256);
    ExemplarExtractOptions o;
    o.resolution = 256;
    o.rotationsDeg = {0};
    o.crops = {{"middle", cv::Rect2d(32, 48, 192, 160), false}};
    const auto r = extractExemplars(src, o);
    const cv::Mat m = interior(r.uv.mask, 24);
    const auto [rmse, corr] = test::rmseAndCorrelation(r.uv.h, test::syntheticTruth(256, 256), m);
    std::printf("  laplacian route (scale %.1f mm): rmse %.4f mm, correlation %.4f\n", o.smoothScaleMm, rmse, corr);
    EXPECT_EQ(r.route, SmoothRoute::Laplacian);
    EXPECT_GT(corr, 0.75);  // weaker than registration: smoothing also flattens the expression
}

TEST(ExemplarRotation, RotatedGradientEqualsGradientOfRotatedHeight) {
    // A smooth random-phase height field whose gradient channels are its own Sobel gradient.
    const int n = 160;
    Exemplar e;
    e.name = "t";
    e.h = cv::Mat(n, n, CV_32F);
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x)
            e.h.at<float>(y, x) = static_cast<float>(0.4 * std::sin(0.21 * x + 0.05 * y) + 0.3 * std::cos(0.13 * y - 0.08 * x) +
                                                     0.2 * std::sin(0.17 * (x + y)));
    sobelGradient(e.h, e.gx, e.gy);
    e.mmPerPixel = 0.25;
    for (double deg : {30.0, 60.0, 90.0, 120.0, 150.0}) {
        const Exemplar r = rotateExemplar(e, deg);
        cv::Mat gx, gy;
        sobelGradient(r.h, gx, gy);
        cv::Mat m;
        cv::erode(r.validMask(), m, cv::Mat(), cv::Point(-1, -1), 3, cv::BORDER_CONSTANT, cv::Scalar(0));
        ASSERT_GT(cv::countNonZero(m), n * n / 4);
        double err = 0, ref = 0, naive = 0;
        for (int y = 0; y < m.rows; ++y)
            for (int x = 0; x < m.cols; ++x)
                if (m.at<uchar>(y, x)) {
                    const double ex = r.gx.at<float>(y, x) - gx.at<float>(y, x), ey = r.gy.at<float>(y, x) - gy.at<float>(y, x);
                    err += ex * ex + ey * ey;
                    ref += gx.at<float>(y, x) * gx.at<float>(y, x) + gy.at<float>(y, x) * gy.at<float>(y, x);
                }
        // The naive alternative (rotate the gradient images but not the vectors) is far off.
        ExemplarPlanes p{e.h, e.gx, e.gy, e.validMask(), cv::Mat()};
        CropTransform tf;
        tf.rotationDeg = deg;
        tf.sourcePitchMm = {0.25, 0.25};
        const ExemplarPlanes rp = cropAndRotate(p, cv::Rect2d(0, 0, n, n), tf);
        cv::Mat rgx, rgy;  // un-rotate the vectors to get the naive resampled channels
        const double th = deg * M_PI / 180;
        rgx = std::cos(th) * rp.gx - std::sin(th) * rp.gy;
        rgy = std::sin(th) * rp.gx + std::cos(th) * rp.gy;
        for (int y = 0; y < m.rows; ++y)
            for (int x = 0; x < m.cols; ++x)
                if (m.at<uchar>(y, x)) {
                    const double ex = rgx.at<float>(y, x) - gx.at<float>(y, x), ey = rgy.at<float>(y, x) - gy.at<float>(y, x);
                    naive += ex * ex + ey * ey;
                }
        const double rel = std::sqrt(err / ref), relNaive = std::sqrt(naive / ref);
        std::printf("  rotation %5.1f deg: relative gradient error %.4f (naive, vectors not turned: %.3f)\n", deg, rel, relNaive);
        EXPECT_LT(rel, 0.05);
        EXPECT_GT(relNaive, 0.4);
        EXPECT_DOUBLE_EQ(r.mmPerPixel, 0.25);
    }
}

namespace {
double iou(const cv::Rect2d& a, const cv::Rect2d& b) {
    const double inter = (a & b).area();
    return inter / (a.area() + b.area() - inter);
}
}  // namespace

TEST(ExemplarAutoCrop, WrinkleEnergyPicksTheLinesNotTheStrongerPores) {
    // 400 x 300 heights: isotropic pores everywhere, a stronger isotropic blob field on the
    // right and a weaker patch of parallel furrows at (60..180, 90..170). The line score
    // (energy x coherence^2) must pick the furrows although the blobs carry more energy.
    const int W = 400, H = 300;
    cv::Mat h(H, W, CV_32F);
    cv::RNG rng(7);
    rng.fill(h, cv::RNG::NORMAL, 0.0, 0.02);
    cv::GaussianBlur(h, h, cv::Size(), 1.5);
    const cv::Rect2d lines(60, 90, 120, 80);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            float& v = h.at<float>(y, x);
            if (lines.contains(cv::Point2d(x, y))) v += static_cast<float>(-0.15 * std::pow(std::max(0.0, std::sin(0.35 * y)), 4));
            if (x > 260) v += static_cast<float>(0.25 * std::sin(0.4 * x) * std::sin(0.4 * y));  // egg-crate: isotropic
        }
    cv::Mat mask(H, W, CV_8U, cv::Scalar(255));
    const cv::Rect2d r = findWrinkleCrop(h, mask, cv::Size(120, 80));
    ASSERT_FALSE(r.empty());
    std::printf("  wrinkle crop (%.0f, %.0f, %.0f x %.0f), IoU with the furrow patch %.2f\n", r.x, r.y, r.width, r.height,
                iou(r, lines));
    EXPECT_GT(iou(r, lines), 0.6);

    // Invalid texels: with the furrow patch masked out the crop must avoid it.
    cv::Mat holed = mask.clone();
    holed(cv::Rect(80, 110, 60, 40)).setTo(0);
    const cv::Rect2d r2 = findWrinkleCrop(h, holed, cv::Size(120, 80));
    ASSERT_FALSE(r2.empty());
    EXPECT_EQ((r2 & cv::Rect2d(80, 110, 60, 40)).area(), 0.0);

    // Nothing qualifies: a crop larger than the image, or a mostly invalid image.
    EXPECT_TRUE(findWrinkleCrop(h, mask, cv::Size(W + 1, 80)).empty());
    EXPECT_TRUE(findWrinkleCrop(h, cv::Mat(H, W, CV_8U, cv::Scalar(0)), cv::Size(120, 80)).empty());
    EXPECT_THROW(findWrinkleCrop(cv::Mat(H, W, CV_8U, cv::Scalar(0)), mask, cv::Size(120, 80)), InvalidInputError);
}

TEST(ExemplarAutoCrop, ForeheadCropSitsAboveTheBrowLandmarks) {
    // A flat 100 x 100 mm grid, UV = position / 100 (v up), 1 mm per vertex; 68 landmarks
    // with the brows (17..26) on a gentle arch between x = 25 and 75 mm, top at y = 60 mm.
    const int n = 101;
    FaceMesh m;
    m.vertices.resize(n * n, 3);
    m.uvs.resize(n * n, 2);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            m.vertices.row(j * n + i) << i, j, 0;
            m.uvs.row(j * n + i) << i / 100.0, j / 100.0;
        }
    m.triangles.resize(2 * (n - 1) * (n - 1), 3);
    int f = 0;
    for (int j = 0; j + 1 < n; ++j)
        for (int i = 0; i + 1 < n; ++i) {
            const int a = j * n + i;
            m.triangles.row(f++) << a, a + 1, a + n + 1;
            m.triangles.row(f++) << a, a + n + 1, a + n;
        }
    m.uvTriangles = m.triangles;
    std::vector<int> lm(68, 0);
    for (int l = 17; l <= 26; ++l) {
        const int i = 25 + (l - 17) * 50 / 9;
        const int j = 60 - std::abs(l - 21) / 2;  // arch: highest (60 mm) in the middle
        lm[l] = j * n + i;
    }
    const int W = 1000, Hpx = 1000;  // 0.1 mm per texel
    const cv::Rect2d r = foreheadCropFromLandmarks(m, lm, W, Hpx, 0.1, 30.0, 8.0);
    // Texel row of v = 0.60 is (1 - 0.6) * 1000 - 0.5 = 399.5; the crop ends 8 mm (80 px) above it and is 300 px tall.
    EXPECT_NEAR(r.x, 0.25 * W - 0.5, 1e-6);
    EXPECT_NEAR(r.x + r.width, 0.75 * W - 0.5, 1e-6);
    EXPECT_NEAR(r.y + r.height, 399.5 - 80, 1e-6);
    EXPECT_NEAR(r.height, 300, 1e-6);
    // Clipped to the image when the forehead runs off the top.
    const cv::Rect2d tall = foreheadCropFromLandmarks(m, lm, W, Hpx, 0.1, 50.0, 8.0);
    EXPECT_NEAR(tall.y, 0.0, 1e-9);
    EXPECT_NEAR(tall.y + tall.height, 319.5, 1e-6);
    // Bad input is refused with a reason.
    EXPECT_THROW(foreheadCropFromLandmarks(m, std::vector<int>(20, 0), W, Hpx, 0.1), InvalidInputError);
    std::vector<int> bad = lm;
    bad[19] = n * n + 5;
    EXPECT_THROW(foreheadCropFromLandmarks(m, bad, W, Hpx, 0.1), InvalidInputError);
    FaceMesh noUv = m;
    noUv.uvs.resize(0, 2);
    EXPECT_THROW(foreheadCropFromLandmarks(noUv, lm, W, Hpx, 0.1), InvalidInputError);
    EXPECT_THROW(foreheadCropFromLandmarks(m, lm, W, Hpx, 0.0), InvalidInputError);
}

TEST(ExemplarAutoCrop, ExtractionWithoutCropFindsTheFurrows) {
    // No --crop and no landmarks: the wrinkle-energy crop (30 x 15 mm) must land on the
    // sheet's furrows (y 12..30 mm, x 8..52 mm), not on the flat rim.
    const auto s = test::makeSyntheticSheet(0.5);
    ExemplarSource src;
    src.detail = s.detail;
    src.smooth = s.expression;
    src.texture = test::syntheticTexture(256, 256);
    ExemplarExtractOptions o;
    o.resolution = 256;
    o.autoCropWidthMm = 30;
    o.autoCropHeightMm = 15;
    const auto r = extractExemplars(src, o);
    ASSERT_EQ(r.cropsPx.size(), 1u);
    EXPECT_EQ(r.cropsPx[0].name, "auto");
    const cv::Rect2d c = r.cropsPx[0].rect;
    const double cx = 60.0 * (c.x + c.width / 2) / 256, cy = 40.0 * (1.0 - (c.y + c.height / 2) / 256);
    std::printf("  automatic crop centre at (%.1f, %.1f) mm on the sheet\n", cx, cy);
    EXPECT_GT(cy, 12);
    EXPECT_LT(cy, 30);
    EXPECT_GT(cx, 8);
    EXPECT_LT(cx, 52);
    EXPECT_EQ(r.set.size(), 6);
}

TEST(ExemplarExtract, SetHasSixRotationsMaskedBordersPitchAndRoundTrips) {
    const auto s = test::makeSyntheticSheet(0.5);
    ExemplarSource src;
    src.detail = s.detail;
    src.smooth = s.expression;
    src.texture = test::syntheticTexture(256, 256);
    src.provenance = {{"mesh", "synthetic"}};
    ExemplarExtractOptions o;
    o.resolution = 256;
    o.targetMmPerPixel = 0.25;
    o.crops = {{"uvcrop", cv::Rect2d(0.2, 0.25, 0.6, 0.5), true}};
    const auto r = extractExemplars(src, o);
    ASSERT_EQ(r.set.size(), 6);
    EXPECT_EQ(r.route, SmoothRoute::Given);
    // UV crop 0.6 x 0.5 of a 60 x 40 mm sheet = about 36 x 20 mm (x a little longer: bend, stretch) at 0.25 mm/px.
    const Exemplar& e0 = r.set.exemplars[0];
    EXPECT_NEAR(e0.width(), 36 / 0.25, 10);
    EXPECT_NEAR(e0.height(), 20 / 0.25, 2);
    EXPECT_GT(cv::countNonZero(e0.validMask()), 0.97 * e0.width() * e0.height());  // only the resampled rim may drop
    const Exemplar& e90 = r.set.exemplars[3];
    EXPECT_EQ(e90.rotationDeg, 90);
    EXPECT_NEAR(e90.width(), e0.height(), 1);
    EXPECT_NEAR(e90.height(), e0.width(), 1);
    const Exemplar& e30 = r.set.exemplars[1];
    const int invalid = e30.width() * e30.height() - cv::countNonZero(e30.validMask());
    EXPECT_GT(invalid, 0);                       // rotated corners are masked ...
    EXPECT_EQ(e30.h.at<float>(0, 0), 0.0f);      // ... and hold 0, flagged by the mask
    EXPECT_EQ(e30.validMask().at<uchar>(0, 0), 0);
    for (const auto& e : r.set.exemplars) EXPECT_DOUBLE_EQ(e.mmPerPixel, 0.25);
    // Heights in the crop are the furrows (mm).
    double mn, mx;
    cv::minMaxLoc(e0.h, &mn, &mx, nullptr, nullptr, e0.validMask());
    EXPECT_LT(mn, -0.45);
    EXPECT_GT(mx, -0.05);
    // Save and load back.
    auto dir = test::tempDir("exemplar_set");
    ExemplarExtractResult copy = r;
    saveExemplarOutput(copy, dir.string(), true);
    EXPECT_TRUE(std::filesystem::exists(dir / "manifest.json"));
    EXPECT_TRUE(std::filesystem::exists(dir / "preview.png"));
    EXPECT_TRUE(std::filesystem::exists(dir / "uv_height.exr"));
    const ExemplarSet back = ExemplarSet::load(dir.string());
    ASSERT_EQ(back.size(), 6);
    EXPECT_EQ(back.exemplars[1].name, "uvcrop_r030");
    EXPECT_EQ(cv::norm(back.exemplars[1].h, r.set.exemplars[1].h, cv::NORM_INF), 0.0);
    const auto manifest = readJson((dir / "manifest.json").string());
    EXPECT_EQ(manifest["meta"]["route"], "given-smooth");
    EXPECT_EQ(manifest["meta"]["mesh"], "synthetic");
    std::filesystem::remove_all(dir);
}

TEST(ExemplarExtract, RejectsBadInput) {
    const auto s = test::makeSyntheticSheet(1.0);
    ExemplarSource src;
    src.detail = s.detail;
    src.texture = test::syntheticTexture(64, 64);
    ExemplarExtractOptions o;
    o.resolution = 64;
    o.crops = {{"out", cv::Rect2d(100, 100, 20, 20), false}};
    EXPECT_THROW(extractExemplars(src, o), InvalidInputError);  // crop outside
    o.crops.clear();
    ExemplarSource noTex = src;
    noTex.texture = cv::Mat();
    EXPECT_THROW(extractExemplars(noTex, o), InvalidInputError);
    ExemplarSource noUv = src;
    noUv.detail.uvs.resize(0, 2);
    noUv.detail.uvTriangles.resize(0, 3);
    EXPECT_THROW(extractExemplars(noUv, o), InvalidInputError);
    ExemplarSource unknownUnits = src;
    unknownUnits.detail.units = "unknown";
    EXPECT_THROW(extractExemplars(unknownUnits, o), InvalidInputError);
    ExemplarSource disp = src;
    disp.displacement = cv::Mat(64, 64, CV_8U, cv::Scalar(128));
    EXPECT_THROW(extractExemplars(disp, o), InvalidInputError);  // displacement scale not set
}

TEST(ExemplarCli, WritesASetAndExitsTwoOnBadInput) {
    const std::string tool = test::toolPath("wrinkle-extract");
    if (!std::filesystem::exists(tool)) GTEST_SKIP() << "wrinkle-extract not built";
    const auto s = test::makeSyntheticSheet(1.0);
    auto dir = test::tempDir("exemplar_cli");
    writeMesh((dir / "detail.obj").string(), s.detail);
    writeMesh((dir / "smooth.obj").string(), s.expression);
    writeImage((dir / "tex.png").string(), test::syntheticTexture(128, 128));
    const std::string base = tool + " --mesh " + (dir / "detail.obj").string() + " --texture " + (dir / "tex.png").string() +
                             " --units mm --resolution 128";
    const std::string ok = base + " --smooth " + (dir / "smooth.obj").string() +
                           " --crop-uv 0.2,0.2,0.8,0.8 --rotations 0,45 --out " + (dir / "set").string() + " --preview > " +
                           (dir / "log.txt").string() + " 2>&1";
    EXPECT_EQ(std::system(ok.c_str()), 0);
    EXPECT_TRUE(std::filesystem::exists(dir / "set" / "manifest.json"));
    EXPECT_TRUE(std::filesystem::exists(dir / "set" / "preview.png"));
    EXPECT_EQ(ExemplarSet::load((dir / "set").string()).size(), 2);
    auto exitCode = [](const std::string& cmd) {
        const int st = std::system((cmd + " > /dev/null 2>&1").c_str());
        return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    };
    EXPECT_EQ(exitCode(tool + " --mesh /nonexistent.obj --texture " + (dir / "tex.png").string() + " --out " +
                       (dir / "x").string()),
              2);  // missing input file: bad input
    EXPECT_EQ(exitCode(base + " --crop-uv 0.2,0.2 --out " + (dir / "y").string()), 2);
    EXPECT_EQ(exitCode(base + " --rotations abc --out " + (dir / "y").string()), 2);
    EXPECT_EQ(exitCode(tool + " --texture " + (dir / "tex.png").string()), 2);  // --mesh missing
    EXPECT_EQ(exitCode(tool + " --help"), 0);
    std::filesystem::remove_all(dir);
}

// Lee Perry-Smith (../shared/data/leeperrysmith): base mesh + displacement map route.
// Units measured on the mesh: head length (glabella-opisthocranion, typical 197 mm) spans
// 0.232 units, cranial breadth (155 mm) 0.167 units, vertex-chin (232 mm) about 0.236 units
// => about 900 mm per unit (0.11 units per cm). Displacement scale: undocumented; 4 mm per
// map unit (full 8-bit range = 4 mm) puts the forehead line at about 0.3-0.5 mm depth, inside
// the 0.1-1 mm range of real furrows. This is an assumption, not a measurement.
TEST(ExemplarRealData, LeePerrySmithForeheadAndCrowsFeet) {
    WRINKLE_REQUIRE_DATA("leeperrysmith");
    const std::string d = data + "/leeperrysmith/";
    ExemplarSource src;
    src.detail = readMesh(d + "LeePerrySmith.obj");
    src.texture = readColorImage(d + "Map-COL.jpg");
    src.displacement = cv::imread(d + "Infinite-Level_02_Disp_NoSmoothUV-4096.jpg", cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(src.displacement.empty());
    {   // Scale check against the tangent-space normal map of the same detail (1024^2).
        const cv::Mat nm = readColorImage(d + "Infinite-Level_02_Tangent_SmoothUV.jpg");
        const UvRaster r1 = rasterizeUv(src.detail, 1024, 1024);
        const TexelPitch p1 = texelPitch(src.detail, r1, 900.0);
        for (const auto& [name, rc] : std::vector<std::pair<std::string, cv::Rect>>{
                 {"forehead", cv::Rect(410, 123, 205, 113)}, {"face", cv::Rect(307, 51, 410, 512)}}) {
            const auto fit = estimateDisplacementScale(src.displacement, nm, r1, p1, 3.0, rc);
            std::printf("  %s: %s\n", name.c_str(), fit.report().c_str());
        }
    }
    ExemplarExtractOptions o;
    o.resolution = 2048;
    o.mmPerUnit = 900;
    o.displacement.scaleMm = 4.0;
    o.displacement.highPassMm = 3.0;
    o.crops = {{"forehead", cv::Rect2d(0.40, 0.77, 0.20, 0.11), true},
               {"crowsfeet_left", cv::Rect2d(0.35, 0.65, 0.06, 0.08), true},
               {"crowsfeet_right", cv::Rect2d(0.60, 0.65, 0.06, 0.08), true}};
    auto r = extractExemplars(src, o);
    std::printf("%s\n", r.report().c_str());
    ASSERT_EQ(r.set.size(), 18);
    for (const auto& e : r.set.exemplars)
        if (e.rotationDeg == 0)
            std::printf("  %s: %dx%d px, %.3f mm/px, h [%.3f, %.3f] mm, std %.3f mm\n", e.name.c_str(), e.width(), e.height(),
                        e.mmPerPixel, e.meta.value("hMinMm", 0.0), e.meta.value("hMaxMm", 0.0), e.meta.value("hStdMm", 0.0));
    const Exemplar& fh = r.set.exemplars[0];
    EXPECT_NEAR(fh.mmPerPixel, 0.24, 0.05);  // 2048 texels over the UV square at ~0.9 m per unit
    // The forehead line: some row of the forehead crop is a long furrow (mean height along the row
    // well below zero, far below the crop's spread).
    cv::Mat rowMean;
    cv::reduce(fh.h, rowMean, 1, cv::REDUCE_AVG);
    double mn, mx;
    cv::minMaxLoc(rowMean, &mn, &mx);
    std::printf("  forehead: deepest row mean %.3f mm, crop std %.3f mm\n", mn, fh.meta.value("hStdMm", 0.0));
    // Row means of a lineless crop scatter by about std / sqrt(width / 20) = 0.006 mm here.
    EXPECT_LT(mn, -3.0 * fh.meta.value("hStdMm", 1.0) / std::sqrt(fh.width() / 20.0));
    const auto out = std::filesystem::path(WRINKLE_BUILD_DIR) / "exemplar_leeperrysmith";
    saveExemplarOutput(r, out.string(), true, 200);
    std::printf("  wrote %s/preview.png\n", out.string().c_str());
    EXPECT_TRUE(std::filesystem::exists(out / "preview.png"));
}
