// Wrinkled blendshapes (issue 8, paper section 4): a built-in person captured by
// the face lab with ground-truth wrinkles that deepen with the expressions, the
// rig built from those captures, then the wrinkle stage on every expression's
// frontal frame. Scored against the true wrinkle height in the rig's UV space.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <opencv2/imgproc.hpp>

#include "displace_fixtures.hpp"
#include "rig_fixtures.hpp"
#include "test_support.hpp"
#include "wrinkle/blendshape/rig_io.hpp"
#include "wrinkle/blendshape/rig_wrinkles.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/facelab/evaluation.hpp"
#include "wrinkle/geometry/uv_raster.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/io/mesh_io.hpp"

using namespace wrinkle;
namespace fs = std::filesystem;

namespace {

struct WrinkledCase {
    test::RigCase c;
    CaptureOptions capture;
    RigBuildResult built;
    RigWrinkleResult wrinkles;
    fs::path dir;
};

const WrinkledCase& wrinkledCase() {
    static const WrinkledCase w = [] {
        WrinkledCase k;
        k.c = test::builtinCase(101, 81, {"browRaiser", "smile"});
        k.capture = test::wrinkledCaptureOptions(k.c.truth);
        ScanSetOptions scan;
        scan.distanceM = 0.55;
        scan.yawsDeg = {0, -15, 15};
        scan.pitchesDeg = {0, 0, 0};
        scan.framesPerView = 2;
        k.dir = test::tempDir("rig_wrinkles");
        writeScanSet((k.dir / "captures").string(), k.c.truth, {"neutral", "browRaiser", "smile"}, scan, k.capture, 5);
        k.built = buildRig(k.c.templ, (k.dir / "captures").string());
        RigWrinkleOptions ro;
        ro.synth.synth.threads = 2;
        k.wrinkles = synthesizeRigWrinkles(k.built, test::skinPatchExemplars(), ro);
        for (const auto& e : k.wrinkles.expressions) std::printf("  %s\n%s\n", e.line().c_str(), e.synthReport.c_str());
        std::printf("  %s\n", k.wrinkles.report().c_str());
        return k;
    }();
    return w;
}

}  // namespace

TEST(RigWrinkles, WrinkledShapesMoveOnlyInTheWrinkleRegionsAndFollowTheTrueHeight) {
    const WrinkledCase& w = wrinkledCase();
    const Rig& rig = w.built.rig;
    ASSERT_EQ(rig.numShapes(), 2) << w.built.report();
    ASSERT_EQ(w.wrinkles.expressions.size(), 2u);
    ASSERT_EQ(w.wrinkles.shapes.size(), 2u) << w.wrinkles.report();
    // Same grid, same UVs: the rig's UV space is the truth's, where the wrinkle field lives.
    ASSERT_EQ(rig.neutral.uvs.rows(), w.c.truth.neutral.uvs.rows());
    ASSERT_LT((rig.neutral.uvs - w.c.truth.neutral.uvs).cwiseAbs().maxCoeff(), 1e-9);
    for (size_t s = 0; s < w.wrinkles.shapes.size(); ++s) {
        const WrinkledShape& ws = w.wrinkles.shapes[s];
        const RigWrinkleReport& rep = w.wrinkles.expressions[s];
        EXPECT_TRUE(rep.ok) << rep.line();
        EXPECT_GT(rep.regions, 0) << rep.line();
        const test::WrinkleScore sc = test::scoreWrinkledShape(w.c, rig, w.wrinkles, s, w.capture);
        std::printf("  %s; refined mesh %d vertices\n", sc.report().c_str(), ws.refined.numVertices());
        ASSERT_GT(sc.compared, 30) << sc.report();
        EXPECT_LE(sc.maxOutsideMm, 0.1) << sc.report();  // the smooth shape outside the wrinkle regions
        EXPECT_GT(sc.maxInsideMm, 0.05) << sc.report();  // displaced inside
        EXPECT_GT(sc.correlation, 0.1) << sc.report();   // and like the true wrinkles
        EXPECT_LE(rep.maxOutsideMm, 0.1) << rep.line();  // the refined mesh too
        // The refined mesh: more vertices, the rig's first and in order (= the rig-topology shape).
        ASSERT_GT(ws.refined.numVertices(), rig.numVertices()) << ws.name;
        EXPECT_LT((ws.refined.vertices.topRows(rig.numVertices()) - ws.vertices).cwiseAbs().maxCoeff(), 1e-12);
    }
}

TEST(RigWrinkles, RigFolderListsBothVersionsAndReadsBack) {
    const WrinkledCase& w = wrinkledCase();
    const Rig& rig = w.built.rig;
    ASSERT_EQ(w.wrinkles.shapes.size(), 2u);
    // One expression without a colour frame: reported, its smooth shape kept.
    std::vector<FrontalView> views = w.built.views;
    views[1].rgb = cv::Mat();
    RigWrinkleOptions only1;
    only1.expressions = {rig.names[1]};
    const RigWrinkleResult failed = synthesizeRigWrinkles(rig, views, test::skinPatchExemplars(), only1);
    ASSERT_EQ(failed.expressions.size(), 1u);
    EXPECT_FALSE(failed.expressions[0].ok);
    EXPECT_NE(failed.expressions[0].failure.find("no colour frame"), std::string::npos) << failed.expressions[0].failure;
    EXPECT_EQ(failed.failed(), 1);
    EXPECT_TRUE(failed.shapes.empty());
    RigWrinkleResult partial;  // expression 0 wrinkled (from the case), expression 1 failed
    partial.shapes = {w.wrinkles.shapes[0]};
    partial.expressions = {w.wrinkles.expressions[0], failed.expressions[0]};

    RigFolderInfo info = w.built.info;
    partial.addTo(info);
    const fs::path out = w.dir / "rig";
    writeRigFolder(out.string(), rig, info);
    const nlohmann::json m = readJson((out / "manifest.json").string());
    ASSERT_EQ(m["expressions"].size(), 2u);
    const auto& e0 = m["expressions"][0];
    const auto& e1 = m["expressions"][1];
    EXPECT_EQ(e0["file"], rig.names[0] + ".obj");
    EXPECT_EQ(e0["wrinkled"]["file"], "wrinkled/" + rig.names[0] + ".obj");
    EXPECT_EQ(e0["wrinkled"]["refinedFile"], "wrinkled/" + rig.names[0] + ".refined.obj");
    EXPECT_TRUE(fs::exists(out / "wrinkled" / (rig.names[0] + ".refined.obj")));
    EXPECT_EQ(e1["file"], rig.names[1] + ".obj");
    EXPECT_FALSE(e1.contains("wrinkled"));
    EXPECT_NE(e1["wrinkledMissing"].get<std::string>().find("no colour frame"), std::string::npos);
    EXPECT_TRUE(m["build"]["wrinkles"]["expressions"].is_array());

    RigFolderInfo back;
    const Rig r = readRigFolder(out.string(), &back);
    ASSERT_EQ(r.numShapes(), 2);
    for (int i = 0; i < 2; ++i) EXPECT_LT((r.deltas[i] - rig.deltas[i]).cwiseAbs().maxCoeff(), 2e-4);
    ASSERT_EQ(back.wrinkled.size(), 1u);
    EXPECT_EQ(back.wrinkled[0].name, rig.names[0]);
    EXPECT_LT((back.wrinkled[0].vertices - partial.shapes[0].vertices).cwiseAbs().maxCoeff(), 2e-4);
    EXPECT_EQ(back.wrinkled[0].refined.numVertices(), partial.shapes[0].refined.numVertices());
    ASSERT_EQ(back.wrinkledMissing.size(), 1u);
    EXPECT_EQ(back.wrinkledMissing[0].first, rig.names[1]);

    // The wrinkled rig: same neutral and topology, so it exports as morph targets.
    const Rig wr = wrinkledRig(r, back.wrinkled);
    EXPECT_LT((wr.expression(0).vertices - back.wrinkled[0].vertices).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((wr.deltas[1] - r.deltas[1]).cwiseAbs().maxCoeff(), 1e-12);  // no wrinkled version: smooth
    const GltfExportResult g = exportGltf((out / "rig_wrinkled.gltf").string(), wr);
    EXPECT_EQ(g.targets, 2);
    EXPECT_EQ(importGltfRig((out / "rig_wrinkled.gltf").string()).numShapes(), 2);

    // A wrinkled file of another topology is refused, naming it.
    writeMesh((out / "wrinkled" / (rig.names[0] + ".obj")).string(), test::builtinCase(31, 27, {"smile"}).truth.neutral);
    try {
        readRigFolder(out.string());
        ADD_FAILURE() << "no error for a wrinkled shape of another topology";
    } catch (const InvalidInputError& e) {
        EXPECT_NE(std::string(e.what()).find("wrinkled/" + rig.names[0] + ".obj"), std::string::npos) << e.what();
    }
    // Bad inputs to the stage itself.
    EXPECT_THROW(synthesizeRigWrinkles(rig, {}, test::skinPatchExemplars()), InvalidInputError);
    EXPECT_THROW(synthesizeRigWrinkles(rig, w.built.views, ExemplarSet{}), InvalidInputError);
    fs::remove_all(w.dir);
}

// Issue 19: template shapes (build-rig adds them by default) have no capture: the stage
// leaves them smooth without trying, and does not count them as failures.
TEST(RigWrinkles, TemplateShapesWithoutACaptureAreKeptSmoothNotFailed) {
    const WrinkledCase& w = wrinkledCase();
    const Rig& rig = w.built.rig;
    std::vector<FrontalView> views = w.built.views;
    for (auto& v : views) v.captured = false;  // as buildRig marks the shapes it added from the template
    const RigWrinkleResult r = synthesizeRigWrinkles(rig, views, test::skinPatchExemplars());
    EXPECT_TRUE(r.shapes.empty());
    EXPECT_TRUE(r.expressions.empty());
    EXPECT_EQ(r.failed(), 0);
    EXPECT_EQ(r.notCaptured, rig.names);
    EXPECT_NE(r.report().find(std::to_string(rig.numShapes()) + " template shapes without a capture kept smooth"),
              std::string::npos)
        << r.report();
    // Named explicitly, one is tried and fails with the reason (its smooth shape kept).
    RigWrinkleOptions o;
    o.expressions = {rig.names[0]};
    const RigWrinkleResult named = synthesizeRigWrinkles(rig, views, test::skinPatchExemplars(), o);
    ASSERT_EQ(named.expressions.size(), 1u);
    EXPECT_FALSE(named.expressions[0].ok);
    EXPECT_NE(named.expressions[0].failure.find("template shape"), std::string::npos) << named.expressions[0].failure;
    EXPECT_TRUE(named.notCaptured.empty());
}

// Issue 22: the wrinkle maps in the rig's UV space, scored against the true wrinkle
// height there (the face lab's field for that expression alone).
TEST(RigWrinkles, WrinkleMapsFollowTheTrueHeightInUvSpace) {
    const WrinkledCase& w = wrinkledCase();
    ASSERT_EQ(w.wrinkles.shapes.size(), 2u);
    for (size_t s = 0; s < w.wrinkles.shapes.size(); ++s) {
        const WrinkledShape& ws = w.wrinkles.shapes[s];
        ASSERT_FALSE(ws.map.empty()) << ws.name;
        EXPECT_EQ(ws.map.name, ws.name);
        EXPECT_LE(ws.map.mmPerTexel, 0.25) << ws.name;
        EXPECT_EQ(ws.map.width() % 64, 0);
        Eigen::VectorXd weights = Eigen::VectorXd::Zero(w.c.truth.numShapes());
        weights[w.c.truth.find(ws.name)] = 1.0;
        const cv::Mat H = captureWrinkleHeight(w.c.truth, weights, w.capture);
        std::vector<double> a, b;
        int outsideMask = 0;
        for (int y = 0; y < ws.map.height(); ++y)
            for (int x = 0; x < ws.map.width(); ++x) {
                const float d = ws.map.displacementMm.at<float>(y, x);
                if (d == 0) continue;
                if (ws.map.mask.at<uchar>(y, x) == 0) ++outsideMask;
                const Eigen::Vector2d uv = texelToUv(x, y, ws.map.width(), ws.map.height());
                const Eigen::Vector2d t = uvToTexel(uv, H.cols, H.rows);
                const double h = sampleBilinear(H, t.x(), t.y());
                if (!std::isfinite(h)) continue;
                a.push_back(d);
                b.push_back(h);
            }
        const double corr = a.size() > 2 ? test::pearson(a, b) : 0.0;
        std::printf("  %s map %dx%d at %.3f mm/texel, max %.3f mm: %zu wrinkle texels, correlation with the true "
                    "height %.3f, %d outside the region mask\n",
                    ws.name.c_str(), ws.map.width(), ws.map.height(), ws.map.mmPerTexel, ws.map.maxAbsMm(), a.size(), corr,
                    outsideMask);
        EXPECT_GT(a.size(), 1000u) << ws.name;
        EXPECT_GT(ws.map.maxAbsMm(), 0.05) << ws.name;
        EXPECT_GT(corr, 0.4) << ws.name;  // measured 0.69 (browRaiser), 0.86 (smile)
        EXPECT_LT(outsideMask, int(a.size() / 20)) << ws.name;  // the regions the map came from hold it
    }
}
