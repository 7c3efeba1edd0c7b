// Wrinkle maps (issue 22): bake, pitch, normal maps, files, rig manifest, Eq. 3 on
// the maps and the wrinkled surface of a frame. Generated data with exact answers.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "test_support.hpp"
#include "wrinkle/blendshape/rig_io.hpp"
#include "wrinkle/wrinklemap/wrinkle_blend.hpp"
#include "wrinkle/wrinklemap/wrinkle_map.hpp"
#include "wrinkle/wrinklemap/wrinkle_map_io.hpp"
#include "wrinkle/wrinklemap/wrinkled_surface.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/io/mesh_io.hpp"

using namespace wrinkle;
namespace fs = std::filesystem;

namespace {

/// A flat n x n vertex grid over side_mm x side_mm (z = 0, mm), UVs = position / side.
FaceMesh grid(int n, double sideMm) {
    FaceMesh m;
    m.units = "mm";
    m.vertices.resize(n * n, 3);
    m.uvs.resize(n * n, 2);
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const double u = double(x) / (n - 1), v = double(y) / (n - 1);
            m.vertices.row(y * n + x) << u * sideMm, v * sideMm, 0;
            m.uvs.row(y * n + x) << u, v;
        }
    m.triangles.resize(2 * (n - 1) * (n - 1), 3);
    int f = 0;
    for (int y = 0; y + 1 < n; ++y)
        for (int x = 0; x + 1 < n; ++x) {
            const int a = y * n + x, b = a + 1, c = a + n + 1, d = a + n;
            m.triangles.row(f++) << a, b, c;
            m.triangles.row(f++) << a, c, d;
        }
    m.uvTriangles = m.triangles;
    updateNormals(m);
    return m;
}

/// A wrinkle-stage result on the grid: displacement `fn(x_mm, y_mm)` per vertex, the
/// height-image position of a vertex = its (x, y) in mm, one region box.
DisplaceResult fakeResult(const FaceMesh& g, double (*fn)(double, double)) {
    DisplaceResult r;
    r.mesh = g;
    r.displacementMm.resize(g.numVertices());
    for (int v = 0; v < g.numVertices(); ++v) {
        r.displacementMm[v] = fn(g.vertices(v, 0), g.vertices(v, 1));
        r.pixel.emplace_back(g.vertices(v, 0), g.vertices(v, 1));
    }
    return r;
}

double ramp(double x, double) { return 0.01 * x - 0.05; }

WrinkleMap randomSparseMap(const std::string& name, int side, std::mt19937& rng) {
    WrinkleMap m;
    m.name = name;
    m.displacementMm = cv::Mat::zeros(side, side, CV_32F);
    m.mask = cv::Mat::zeros(side, side, CV_8U);
    std::uniform_int_distribution<int> pos(0, side - 40);
    std::uniform_real_distribution<float> val(-0.8f, 0.3f);
    for (int k = 0; k < 3; ++k) {
        const int x0 = pos(rng), y0 = pos(rng);
        for (int y = y0; y < y0 + 30; ++y)
            for (int x = x0; x < x0 + 30; ++x) m.displacementMm.at<float>(y, x) = val(rng);
        cv::rectangle(m.mask, cv::Rect(x0 + 5, y0 - 3, 30, 30), cv::Scalar(200), cv::FILLED);
    }
    m.mmPerTexel = 0.25;
    return m;
}

}  // namespace

TEST(WrinkleMap, MapPitchAndSideFollowTheUvScale) {
    const FaceMesh g = grid(11, 10.0);  // 10 mm over the whole UV square
    const MapPitch p = measureMapPitch(g, 40);
    EXPECT_NEAR(p.medianMm, 0.25, 1e-9);
    EXPECT_NEAR(p.p90Mm, 0.25, 1e-9);
    EXPECT_EQ(wrinkleMapSide(g), 256);  // 40 texels needed, the minimum side is 256
    const FaceMesh big = grid(11, 200.0);  // 200 mm: 800 texels at 0.25 mm, + 5 % margin -> 896 (multiple of 64)
    EXPECT_EQ(wrinkleMapSide(big), 896);
    EXPECT_LE(measureMapPitch(big, wrinkleMapSide(big)).medianMm, 0.25);
    WrinkleMapOptions small;
    small.maxSide = 512;
    EXPECT_EQ(wrinkleMapSide(big, small), 512);
    FaceMesh noUv = g;
    noUv.uvs.resize(0, 2);
    EXPECT_THROW(measureMapPitch(noUv, 64), InvalidInputError);
}

TEST(WrinkleMap, BakeInterpolatesTheFinalDisplacementAndMasksTheRegions) {
    const FaceMesh g = grid(21, 10.0);
    const DisplaceResult r = fakeResult(g, ramp);
    const std::vector<cv::Rect> region{cv::Rect(0, 0, 3, 10)};  // x in [0, 3] mm (+6 grown)
    const WrinkleMap m = bakeWrinkleMap(r, region, 64);
    ASSERT_EQ(m.width(), 64);
    ASSERT_EQ(m.mask.type(), CV_8UC1);
    double maxErr = 0;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            const double xmm = (x + 0.5) / 64 * 10.0;  // u = x / side; the grid's x = 10 u
            maxErr = std::max(maxErr, std::abs(m.displacementMm.at<float>(y, x) - ramp(xmm, 0)));
        }
    EXPECT_LT(maxErr, 1e-5);  // linear field, linear interpolation: exact
    EXPECT_NEAR(m.mmPerTexel, 10.0 / 64, 1e-9);
    // Region box [0, 3] grown by 6 px (= 6 mm here) covers x <= 9 mm: the last column is outside.
    EXPECT_EQ(m.mask.at<uchar>(32, 2), 255);
    EXPECT_EQ(m.mask.at<uchar>(32, 63), 0);
    DisplaceResult bad = r;
    bad.mesh.uvs.resize(0, 2);
    EXPECT_THROW(bakeWrinkleMap(bad, region, 64), InvalidInputError);
}

TEST(WrinkleMap, NormalMapOfARampTiltsAgainstTheSlope) {
    const FaceMesh g = grid(11, 10.0);
    cv::Mat D(64, 64, CV_32F);
    const double slope = 0.2;  // mm per mm along +u
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) D.at<float>(y, x) = static_cast<float>(slope * (x + 0.5) / 64 * 10.0);
    const cv::Mat n = tangentNormalMap(D, g);
    ASSERT_EQ(n.type(), CV_16UC3);
    const cv::Vec<ushort, 3> px = n.at<cv::Vec<ushort, 3>>(30, 30);  // BGR = (z, y, x)
    auto dec = [](ushort v) { return v / 65535.0 * 2.0 - 1.0; };
    const Eigen::Vector3d want = Eigen::Vector3d(-slope, 0, 1).normalized();
    EXPECT_NEAR(dec(px[2]), want.x(), 1e-3);
    EXPECT_NEAR(dec(px[1]), want.y(), 1e-3);
    EXPECT_NEAR(dec(px[0]), want.z(), 1e-3);
}

TEST(WrinkleMapFiles, RoundTripAndBadInputGiveClearErrors) {
    const fs::path dir = test::tempDir("wrinkle_map_io");
    const FaceMesh g = grid(11, 10.0);
    std::mt19937 rng(3);
    const WrinkleMap m = randomSparseMap("browRaiser", 128, rng);
    const WrinkleMapFiles rel = writeWrinkleMap(dir.string(), "browRaiser", m, &g);
    EXPECT_EQ(rel.displacement, "browRaiser.exr");
    EXPECT_EQ(rel.normal, "browRaiser_normal.png");
    const WrinkleMapFiles f = WrinkleMapFiles::fromJson(rel.toJson(), dir.string(), "manifest.json");
    const WrinkleMap back = readWrinkleMap(f, "browRaiser");
    EXPECT_EQ(cv::norm(back.displacementMm, m.displacementMm, cv::NORM_INF), 0.0);
    EXPECT_LE(cv::norm(back.mask, m.mask, cv::NORM_INF), 1.0);
    const cv::Mat raw = cv::imread(f.normal, cv::IMREAD_UNCHANGED);
    EXPECT_EQ(raw.depth(), CV_16U);  // 16-bit on disk
    EXPECT_EQ(raw.channels(), 3);

    auto message = [](const auto& fn) {
        try {
            fn();
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    // Wrong size: the manifest says 256 x 256.
    WrinkleMapFiles wrong = f;
    wrong.width = wrong.height = 256;
    std::string e = message([&] { readWrinkleMap(wrong); });
    EXPECT_NE(e.find("browRaiser.exr"), std::string::npos) << e;
    EXPECT_NE(e.find("128x128"), std::string::npos) << e;
    EXPECT_THROW(readWrinkleMap(wrong), InvalidInputError);
    // Truncated EXR.
    const fs::path cut = dir / "cut.exr";
    fs::copy_file(f.displacement, cut);
    fs::resize_file(cut, fs::file_size(cut) / 2);
    WrinkleMapFiles trunc = f;
    trunc.displacement = cut.string();
    e = message([&] { readWrinkleMap(trunc); });
    EXPECT_NE(e.find("cut.exr"), std::string::npos) << e;
    EXPECT_THROW(readWrinkleMap(trunc), IoError);
    // Missing normal texture.
    WrinkleMapFiles missing = f;
    missing.normal = (dir / "nothere_normal.png").string();
    e = message([&] { readWrinkleMap(missing); });
    EXPECT_NE(e.find("nothere_normal.png"), std::string::npos) << e;
    EXPECT_THROW(readWrinkleMap(missing), IoError);
    // Truncated normal PNG.
    const fs::path cutPng = dir / "cut_normal.png";
    fs::copy_file(f.normal, cutPng);
    fs::resize_file(cutPng, fs::file_size(cutPng) / 3);
    WrinkleMapFiles truncPng = f;
    truncPng.normal = cutPng.string();
    EXPECT_THROW(readWrinkleMap(truncPng), IoError);
    // An 8-bit normal map, and one of another size.
    cv::imwrite((dir / "eight.png").string(), cv::Mat(128, 128, CV_8UC3, cv::Scalar(255, 128, 128)));
    WrinkleMapFiles eight = f;
    eight.normal = (dir / "eight.png").string();
    e = message([&] { readWrinkleMap(eight); });
    EXPECT_NE(e.find("16-bit"), std::string::npos) << e;
    cv::imwrite((dir / "small.png").string(), cv::Mat(64, 64, CV_16UC3, cv::Scalar(65535, 32768, 32768)));
    WrinkleMapFiles small = f;
    small.normal = (dir / "small.png").string();
    EXPECT_THROW(readWrinkleMap(small), InvalidInputError);
    // A map without the h channel.
    ExrImage other;
    other.add("gx", cv::Mat::zeros(8, 8, CV_32F));
    writeExr((dir / "noh.exr").string(), other);
    WrinkleMapFiles noh;
    noh.displacement = (dir / "noh.exr").string();
    e = message([&] { readWrinkleMap(noh); });
    EXPECT_NE(e.find("h"), std::string::npos) << e;
    EXPECT_THROW(readWrinkleMap(noh), InvalidInputError);
    fs::remove_all(dir);
}

TEST(WrinkleMapFiles, RigFolderListsTheMapsAndRigsWithoutMapsStillLoad) {
    const fs::path dir = test::tempDir("wrinkle_map_rig");
    Rig rig;
    rig.neutral = grid(11, 10.0);
    rig.names = {"browRaiser", "smile"};
    rig.deltas = {Eigen::MatrixX3d::Constant(rig.numVertices(), 3, 0.1), Eigen::MatrixX3d::Constant(rig.numVertices(), 3, -0.1)};
    writeRigFolder((dir / "plain").string(), rig);
    RigFolderInfo plainInfo;
    EXPECT_NO_THROW(readRigFolder((dir / "plain").string(), &plainInfo));
    EXPECT_TRUE(readRigWrinkleMaps(plainInfo).empty());

    std::mt19937 rng(5);
    RigFolderInfo info;
    WrinkledShape ws;
    ws.name = "browRaiser";
    ws.vertices = rig.neutral.vertices + rig.deltas[0];
    ws.map = randomSparseMap("browRaiser", 64, rng);
    info.wrinkled.push_back(ws);
    writeRigFolder((dir / "maps").string(), rig, info);
    const nlohmann::json m = readJson((dir / "maps" / "manifest.json").string());
    const auto& mj = m["expressions"][0]["wrinkled"]["map"];
    EXPECT_EQ(mj["displacement"], "wrinkled/browRaiser.exr");
    EXPECT_EQ(mj["normal"], "wrinkled/browRaiser_normal.png");
    EXPECT_EQ(mj["channel"], "h");
    EXPECT_EQ(mj["width"], 64);
    RigFolderInfo back;
    readRigFolder((dir / "maps").string(), &back);
    ASSERT_EQ(back.wrinkled.size(), 1u);
    EXPECT_TRUE(back.wrinkled[0].map.empty());  // loaded on demand
    const auto maps = readRigWrinkleMaps(back);
    ASSERT_EQ(maps.size(), 1u);
    EXPECT_EQ(maps[0].name, "browRaiser");
    EXPECT_EQ(cv::norm(maps[0].displacementMm, ws.map.displacementMm, cv::NORM_INF), 0.0);
    // A listed map that is missing: the rig folder names it.
    fs::remove(dir / "maps" / "wrinkled" / "browRaiser_normal.png");
    try {
        readRigFolder((dir / "maps").string());
        ADD_FAILURE() << "a missing wrinkle map was accepted";
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("browRaiser_normal.png"), std::string::npos) << e.what();
    }
    fs::remove_all(dir);
}

TEST(WrinkleBlend, SparseTilesMatchTheNaiveSumMaskedAndUnmasked) {
    std::mt19937 rng(11);
    std::vector<WrinkleMap> maps;
    for (int k = 0; k < 6; ++k) maps.push_back(randomSparseMap("s" + std::to_string(k), 200, rng));  // 200: partial tiles
    Eigen::VectorXd w(6);
    w << 0.9, 0, 0.3, 1.0, 0.05, 0.5;
    for (bool masked : {true, false}) {
        WrinkleBlendOptions o;
        o.masked = masked;
        o.threads = 2;
        const WrinkleMapBlender b(maps, o);
        EXPECT_LT(b.storedShare(), 0.5);
        const cv::Mat fast = b.blend(w), ref = blendWrinkleMapsNaive(maps, w, masked);
        // 16-bit tile codes: within the blender's stated bound (about 1e-5 mm here), not more.
        const double bound = b.quantizationBoundMm(w);
        EXPECT_LT(bound, 5e-5);
        EXPECT_LE(cv::norm(fast, ref, cv::NORM_INF), bound) << "masked " << masked;
        EXPECT_GT(cv::norm(ref, cv::NORM_INF), 0.1);
        cv::Mat out = b.blend(w);
        b.blend(Eigen::VectorXd::Zero(6), out);  // reused buffer, all weights 0: cleared
        EXPECT_EQ(cv::norm(out, cv::NORM_INF), 0.0);
    }
    // Masking matters where a map lies outside its mask.
    EXPECT_GT(cv::norm(blendWrinkleMapsNaive(maps, w, true), blendWrinkleMapsNaive(maps, w, false), cv::NORM_INF), 0.01);
    const std::vector<WrinkleMap> copy = maps;
    const WrinkleMapBlender b(maps);
    for (size_t k = 0; k < maps.size(); ++k)  // the blender leaves its input alone
        EXPECT_EQ(cv::norm(maps[k].displacementMm, copy[k].displacementMm, cv::NORM_INF), 0.0);
    EXPECT_THROW(b.blend(Eigen::VectorXd::Zero(5)), InvalidInputError);
    std::vector<WrinkleMap> mixed = maps;
    mixed.push_back(randomSparseMap("other", 100, rng));
    EXPECT_THROW(WrinkleMapBlender{mixed}, InvalidInputError);
    EXPECT_THROW(WrinkleMapBlender{std::vector<WrinkleMap>{}}, InvalidInputError);
    // Rig weights to map weights by name.
    Rig rig;
    rig.neutral = grid(3, 1.0);
    rig.names = {"s3", "x", "s0"};
    rig.deltas.assign(3, Eigen::MatrixX3d::Zero(9, 3));
    const Eigen::VectorXd mw = wrinkleMapWeights(rig, maps, Eigen::Vector3d(0.7, 0.2, 0.4));
    EXPECT_DOUBLE_EQ(mw[3], 0.7);
    EXPECT_DOUBLE_EQ(mw[0], 0.4);
    EXPECT_DOUBLE_EQ(mw[1], 0.0);
}

TEST(WrinkledSurface, RefinesUnderTheWrinklesAndDisplacesAlongTheNormals) {
    const FaceMesh g = grid(11, 10.0);  // 1 mm edges
    cv::Mat D = cv::Mat::zeros(128, 128, CV_32F);
    cv::circle(D, {64, 64}, 20, cv::Scalar(-0.3), cv::FILLED);
    WrinkledSurfaceOptions o;
    o.maxEdgeMm = 0.2;  // 1 mm edges: three 1-to-4 rounds under the disc
    const FaceMesh w = wrinkledSurface(g, g.vertices, D, o);
    EXPECT_GT(w.numVertices(), 2 * g.numVertices());  // refined under the disc
    EXPECT_LT(w.numVertices(), 16 * g.numVertices());  // ... only there
    int inside = 0, outsideMoved = 0;
    for (int v = 0; v < w.numVertices(); ++v) {
        const double x = w.vertices(v, 0) / 10.0 * 128 - 0.5, y = (1.0 - w.vertices(v, 1) / 10.0) * 128 - 0.5;
        const double r = std::hypot(x - 64, y - 64);
        if (r < 18) {
            EXPECT_NEAR(w.vertices(v, 2), -0.3, 1e-6);
            ++inside;
        } else if (r > 23 && std::abs(w.vertices(v, 2)) > 1e-9)
            ++outsideMoved;
    }
    EXPECT_GT(inside, 150);
    EXPECT_EQ(outsideMoved, 0);
    EXPECT_THROW(wrinkledSurface(g, g.vertices.topRows(5), D), InvalidInputError);
}

TEST(WrinkleMap, IctRigMapSideHoldsAQuarterMillimetre) {
    WRINKLE_REQUIRE_DATA("ict-facekit");
    const FaceMesh neutral = readMesh(data + "/ict-facekit/generic_neutral_mesh.obj", "cm");
    const int side = wrinkleMapSide(neutral);
    const MapPitch p = measureMapPitch(neutral, side);
    std::printf("  ICT neutral: map side %d, pitch median %.3f mm, 90th percentile %.3f mm (at 2048: %.3f mm)\n", side,
                p.medianMm, p.p90Mm, measureMapPitch(neutral, 2048).medianMm);
    EXPECT_LE(p.medianMm, 0.25);
    EXPECT_LE(side, 4096);
}
