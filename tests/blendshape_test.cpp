// Blendshape module (issue 8, rig construction): rig folder and glTF I/O, scan
// fusion against rendered ground truth, and small end-to-end rig builds on the
// built-in face (with bad-input captures), the normal refinement's view gate on plane scans.
// Kept small: few expressions, coarse grids.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>

#include "rig_fixtures.hpp"
#include "test_support.hpp"
#include "wrinkle/blendshape/expression_fit.hpp"
#include "wrinkle/blendshape/rig_io.hpp"
#include "wrinkle/blendshape/scan_fusion.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/geometry/closest_point.hpp"
#include "wrinkle/geometry/mesh_adjacency.hpp"
#include "wrinkle/facelab/capture_scene.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/io/mesh_io.hpp"

using namespace wrinkle;
namespace fs = std::filesystem;

namespace {

Rig smallFace(int columns = 31, int rows = 27) {
    FaceLabOptions o;
    o.columns = columns;
    o.rows = rows;
    return builtinFace(o);
}

std::string messageOf(const std::function<void()>& f) {
    try {
        f();
    } catch (const InvalidInputError& e) {
        return e.what();
    }
    return "(no InvalidInputError)";
}

}  // namespace

TEST(RigIo, FolderRoundTripKeepsShapesNamesAndIndices) {
    const Rig rig = smallFace();
    const auto dir = test::tempDir("rig_io");
    RigFolderInfo info;
    info.neutralSource = "captures/neutral";
    info.sources = {"captures/smile"};
    info.build = {{"note", "test"}};
    writeRigFolder(dir.string(), rig, info);
    ASSERT_TRUE(fs::exists(dir / "manifest.json"));
    RigFolderInfo back;
    const Rig r = readRigFolder(dir.string(), &back);
    ASSERT_EQ(r.numShapes(), rig.numShapes());
    EXPECT_EQ(r.names, rig.names);
    EXPECT_EQ(r.landmarkVertices, rig.landmarkVertices);
    EXPECT_EQ(r.rigidVertices, rig.rigidVertices);
    EXPECT_EQ(r.neutral.units, "mm");
    EXPECT_LT((r.neutral.vertices - rig.neutral.vertices).cwiseAbs().maxCoeff(), 1e-4);
    for (int i = 0; i < rig.numShapes(); ++i) EXPECT_LT((r.deltas[i] - rig.deltas[i]).cwiseAbs().maxCoeff(), 2e-4);
    EXPECT_EQ(back.neutralSource, "captures/neutral");
    ASSERT_FALSE(back.sources.empty());
    EXPECT_EQ(back.sources[0], "captures/smile");
    EXPECT_EQ(back.build["note"], "test");
    fs::remove_all(dir);
}

TEST(RigIo, ExpressionWithOtherVertexCountIsRejectedNamingTheFile) {
    const Rig rig = smallFace();
    const auto dir = test::tempDir("rig_io_bad");
    writeRigFolder(dir.string(), rig, {});
    writeMesh((dir / (rig.names[1] + ".obj")).string(), smallFace(25, 21).neutral);  // other topology
    const std::string msg = messageOf([&] { readRigFolder(dir.string()); });
    EXPECT_NE(msg.find(rig.names[1] + ".obj"), std::string::npos) << msg;
    EXPECT_NE(msg.find("vertices"), std::string::npos) << msg;
    // A manifest landmark out of range, and a missing file.
    nlohmann::json m = readJson((dir / "manifest.json").string());
    writeMesh((dir / (rig.names[1] + ".obj")).string(), rig.expression(1));
    m["landmarkVertices"][0] = rig.numVertices() + 5;
    writeJson((dir / "manifest.json").string(), m);
    EXPECT_NE(messageOf([&] { readRigFolder(dir.string()); }).find("out of range"), std::string::npos);
    fs::remove(dir / "manifest.json");
    EXPECT_THROW(readRigFolder(dir.string()), IoError);
    fs::remove_all(dir);
}

TEST(RigIo, BadNamesAreRefused) {
    Rig rig = smallFace();
    const auto dir = test::tempDir("rig_io_names");
    rig.names[0] = "a/b";
    EXPECT_THROW(writeRigFolder(dir.string(), rig), InvalidInputError);
    rig.names[0] = rig.names[1];
    EXPECT_THROW(writeRigFolder(dir.string(), rig), InvalidInputError);
    fs::remove_all(dir);
}

TEST(RigGltf, MorphTargetsAndAnimationRoundTrip) {
    const Rig rig = smallFace();
    const auto dir = test::tempDir("rig_gltf");
    RigAnimation an;
    for (int f = 0; f < 4; ++f) {
        an.times.push_back(0.1 * f);
        Eigen::VectorXd w = Eigen::VectorXd::Zero(rig.numShapes());
        w[f % rig.numShapes()] = 0.5 + 0.1 * f;
        an.weights.push_back(w);
        an.headPoses.push_back(frontalHeadPose(rig, 0.7, 5.0 * f));
    }
    for (const std::string ext : {".gltf", ".glb"}) {
        const std::string path = (dir / ("rig" + ext)).string();
        const GltfExportResult g = exportGltf(path, rig, {}, &an);
        EXPECT_EQ(g.targets, rig.numShapes());
        EXPECT_EQ(g.frames, 4);
        EXPECT_GE(g.vertices, rig.numVertices());  // UV seams may split vertices
        const Rig back = importGltfRig(path);
        ASSERT_EQ(back.numShapes(), rig.numShapes());
        EXPECT_EQ(back.names, rig.names);
        // Every glTF vertex equals some rig vertex in metres; check the deltas by matching positions.
        const Eigen::MatrixX3d N = 0.001 * rig.neutral.vertices;
        int matched = 0;
        for (int i = 0; i < back.numVertices(); i += 37) {
            Eigen::Index best;
            (N.rowwise() - back.neutral.vertices.row(i)).rowwise().squaredNorm().minCoeff(&best);
            if ((N.row(best) - back.neutral.vertices.row(i)).norm() > 1e-6) continue;
            ++matched;
            for (int s = 0; s < rig.numShapes(); ++s)
                EXPECT_NEAR((back.deltas[s].row(i) - 0.001 * rig.deltas[s].row(best)).norm(), 0.0, 1e-6);
        }
        EXPECT_GT(matched, 5);
    }
    if (fs::exists(dir / "rig.gltf")) {
        const nlohmann::json j = readJson((dir / "rig.gltf").string());
        EXPECT_EQ(j["animations"][0]["channels"].size(), 3u);  // weights, translation, rotation
        EXPECT_EQ(j["meshes"][0]["extras"]["targetNames"].size(), static_cast<size_t>(rig.numShapes()));
    }
    RigAnimation bad = an;
    bad.times[2] = bad.times[1];
    EXPECT_THROW(exportGltf((dir / "bad.gltf").string(), rig, {}, &bad), InvalidInputError);
    bad = an;
    bad.weights[1].resize(2);
    EXPECT_THROW(exportGltf((dir / "bad.gltf").string(), rig, {}, &bad), InvalidInputError);
    EXPECT_FALSE(fs::exists(dir / "bad.gltf"));
    fs::remove_all(dir);
}

namespace {

// Frames of a held neutral at a few head poses, plus the truth to score them.
struct HeldScans {
    Rig rig;
    std::vector<Frame> frames;
    std::vector<Pose> headPoses;
    cv::Mat frontalClean;
};

HeldScans heldScans(const std::vector<double>& yaws, const std::vector<double>& pitches) {
    HeldScans h;
    h.rig = smallFace(81, 67);
    const Eigen::VectorXd w = Eigen::VectorXd::Zero(h.rig.numShapes());
    for (size_t v = 0; v < yaws.size(); ++v) {
        const Pose p = frontalHeadPose(h.rig, 0.7, yaws[v], pitches[v]);
        const CaptureFrame c = renderCapture(h.rig, w, p, {}, 11 + v);
        Frame f;
        f.depth = c.depth;
        f.rgb = c.rgb;
        f.intrinsics = c.intrinsics;
        f.index = static_cast<long long>(v);
        h.frames.push_back(f);
        h.headPoses.push_back(p);
        if (v == 0) h.frontalClean = c.clean.depth;
    }
    return h;
}

}  // namespace

TEST(ScanFusion, RecoversTurnedHeadPosesAndMergesBelowTheSensorNoise) {
    const HeldScans h = heldScans({0, 0, -15, 15, 0}, {0, 0, 0, 0, -10});
    const ScanFusionResult r = fuseScans(h.frames);
    ASSERT_EQ(r.framesUsed, 5) << r.report();
    for (size_t i = 1; i < h.frames.size(); ++i) {
        const Pose truth = h.headPoses[0] * h.headPoses[i].inverse();  // scan i camera -> frontal camera
        const Pose err = truth.inverse() * r.poses[i];
        // Same view: exact. Turned views: point-to-plane ICP slides along the nearly
        // cylindrical face (rotation about the head's vertical axis is weakly observable
        // under 1.3 mm noise), so the pose is only known to ~1 cm / 1 degree; the merged
        // SURFACE (checked below) is what fusion must get right.
        const double tolMm = i == 1 ? 1.0 : 12.0, tolDeg = i == 1 ? 0.1 : 1.2;
        EXPECT_LT(err.translation().norm() * 1000, tolMm) << "scan " << i;
        EXPECT_LT(rotationAngleDeg(err), tolDeg) << "scan " << i;
    }
    // Fused depth vs the clean frontal render: well below one frame's ~1.3 mm noise.
    std::vector<double> err;
    for (int v = 0; v < h.frontalClean.rows; ++v)
        for (int u = 0; u < h.frontalClean.cols; ++u) {
            const float z = r.scan.points.at<cv::Vec3f>(v, u)[2], t = h.frontalClean.at<float>(v, u);
            if (z > 0 && t > 0) err.push_back(std::abs(z - t) * 1000);
        }
    ASSERT_GT(err.size(), 10000u);
    std::nth_element(err.begin(), err.begin() + err.size() / 2, err.end());
    EXPECT_LT(err[err.size() / 2], 0.6);
    const FaceMesh m = fusedScanMesh(r.scan);
    EXPECT_GT(m.numTriangles(), 10000);
}

TEST(ScanFusion, BadFramesAreSkippedWithReasons) {
    HeldScans h = heldScans({0, 10, -10}, {0, 0, 0});
    Frame zero = h.frames[1];
    zero.depth = cv::Mat(zero.depth.size(), CV_32F, cv::Scalar(0));  // not Mat::zeros: that writes into the shared buffer
    Frame mism = h.frames[2];
    cv::Mat small;
    cv::resize(mism.rgb, small, cv::Size(320, 240));
    mism.rgb = small;
    Frame dropped;
    dropped.status = FrameStatus::kDropped;
    dropped.message = "depth/3.png missing";
    std::vector<Frame> frames{dropped, h.frames[0], zero, mism, h.frames[1], h.frames[2]};
    const ScanFusionResult r = fuseScans(frames);
    std::string all;
    for (const auto& s : r.skipped) all += s + "\n";
    EXPECT_EQ(r.framesUsed, 3) << r.report() << "\n" << all;
    ASSERT_EQ(r.skipped.size(), 3u) << all;
    EXPECT_NE(all.find("dropped"), std::string::npos) << all;
    EXPECT_NE(all.find("all-zero depth"), std::string::npos) << all;
    EXPECT_NE(all.find("does not match depth"), std::string::npos) << all;
    // Nothing usable: an empty scan, not an exception.
    EXPECT_TRUE(fuseScans({zero, dropped}).scan.empty());
}

namespace {

// A small built-in case: template = default face, person = wider face, longer nose.
const test::RigCase& smallCase() {
    static const test::RigCase c = test::builtinCase(81, 67, {"smile", "mouthOpen", "browRaiser"});
    return c;
}

}  // namespace

TEST(RigBuild, BuiltinPersonIsRebuiltWithinTheTargets) {
    const auto& c = smallCase();
    const auto dir = test::tempDir("rig_build");
    ScanSetOptions scan;
    scan.framesPerView = 2;
    test::writeCaptures(c, dir.string(), scan);
    const RigBuildResult r = buildRig(c.templ, dir.string());
    ASSERT_EQ(r.rig.numShapes(), 3) << r.report();
    EXPECT_TRUE(r.skipped.empty());
    const auto scores = test::scoreRig(c, r.rig);
    for (const auto& s : scores) {
        std::printf("  %-10s %s\n", s.name.c_str(), s.error.report().c_str());
        EXPECT_LT(s.error.meanMm, 1.0) << s.name << ": " << s.error.report();
        EXPECT_LT(s.error.p95Mm, 2.5) << s.name << ": " << s.error.report();
    }
    // The template alone is measurably wrong for this person (the test can fail).
    const Rig templ = rigForExpressions(c.templ.rig, c.truth.names);
    const double templateMean = test::scoreRig(c, templ).front().error.meanMm;
    EXPECT_GT(templateMean, 1.5);
    EXPECT_LT(scores.front().error.meanMm, 0.5 * templateMean);
    // Rig folder round trip of the built rig.
    writeRigFolder((dir / "rig").string(), r.rig, r.info);
    EXPECT_EQ(readRigFolder((dir / "rig").string()).numShapes(), 3);
    fs::remove_all(dir);
}

TEST(RigBuild, UnusableCapturesAreSkippedAndAnUnusableNeutralStops) {
    const auto& c = smallCase();
    const auto dir = test::tempDir("rig_build_bad");
    ScanSetOptions scan;
    scan.yawsDeg = {0, 15};
    scan.pitchesDeg = {0, 0};
    scan.framesPerView = 1;
    test::writeCaptures(c, dir.string(), scan);
    // mouthOpen: every depth frame all zero; browRaiser: depth files deleted.
    for (const auto& e : fs::directory_iterator(dir / "mouthOpen" / "depth"))
        writeDepthPng(e.path().string(), cv::Mat::zeros(480, 640, CV_32F), 0.2);
    for (const auto& e : fs::directory_iterator(dir / "browRaiser" / "depth")) fs::remove(e.path());
    const RigBuildResult r = buildRig(c.templ, dir.string());
    EXPECT_EQ(r.rig.names, std::vector<std::string>{"smile"});
    ASSERT_EQ(r.skipped.size(), 2u);
    std::string all;
    for (const auto& s : r.skipped) all += s + "\n";
    EXPECT_NE(all.find("mouthOpen: no usable scan"), std::string::npos) << all;
    EXPECT_NE(all.find("browRaiser: no usable scan"), std::string::npos) << all;
    // Neutral unusable: a clear error naming it.
    for (const auto& e : fs::directory_iterator(dir / "neutral" / "depth"))
        writeDepthPng(e.path().string(), cv::Mat::zeros(480, 640, CV_32F), 0.2);
    const std::string msg = messageOf([&] { buildRig(c.templ, dir.string()); });
    EXPECT_NE(msg.find("neutral"), std::string::npos) << msg;
    EXPECT_NE(msg.find("unusable"), std::string::npos) << msg;
    fs::remove_all(dir / "neutral");
    EXPECT_THROW(buildRig(c.templ, dir.string()), InvalidInputError);
    fs::remove_all(dir);
}

namespace {

// A three-vertex template whose shapes are ICT names, each delta a distinct constant.
RigTemplate tinyTemplate(const std::vector<std::string>& names) {
    RigTemplate t;
    t.name = "tiny";
    t.rig.neutral.units = "cm";
    t.rig.neutral.vertices = Eigen::MatrixX3d::Zero(3, 3);
    t.rig.neutral.vertices(1, 0) = t.rig.neutral.vertices(2, 1) = 1.0;
    t.rig.neutral.triangles = Eigen::MatrixX3i(1, 3);
    t.rig.neutral.triangles << 0, 1, 2;
    for (size_t k = 0; k < names.size(); ++k) {
        t.rig.names.push_back(names[k]);
        t.rig.deltas.push_back(Eigen::MatrixX3d::Constant(3, 3, 0.1 * (k + 1)));
    }
    return t;
}

}  // namespace

TEST(RigBuild, TemplateShapesFillWhatNoCaptureGave) {
    const RigTemplate t = tinyTemplate({"mouthSmile_L", "mouthSmile_R", "jawOpen", "mouthLowerDown_L", "eyeBlink_L"});
    RigBuildResult built;
    built.rig.neutral = t.rig.neutral;
    built.rig.neutral.vertices.array() += 0.5;  // the fitted neutral: the template shapes ride on it
    // Captured: "smile" (a recipe of mouthSmile_L + _R at 1), "grin" (mouthLowerDown at 0.5 only) and eyeBlink_L itself.
    for (const char* n : {"smile", "grin", "eyeBlink_L"}) {
        built.rig.names.push_back(n);
        built.rig.deltas.push_back(Eigen::MatrixX3d::Constant(3, 3, -1.0));
        built.views.emplace_back();
    }
    EXPECT_EQ(addTemplateShapes(t, built), 2);
    ASSERT_EQ(built.rig.names, (std::vector<std::string>{"smile", "grin", "eyeBlink_L", "jawOpen", "mouthLowerDown_L"}));
    EXPECT_EQ(built.templateShapes, 2);
    EXPECT_TRUE(built.rig.deltas[3].isApprox(t.rig.deltas[2]));
    EXPECT_TRUE(built.rig.deltas[4].isApprox(t.rig.deltas[3]));
    EXPECT_TRUE(built.rig.deltas[2].isApprox(Eigen::MatrixX3d::Constant(3, 3, -1.0)));  // a captured shape is kept
    ASSERT_EQ(built.views.size(), 5u);
    EXPECT_TRUE(built.views[2].captured);
    EXPECT_FALSE(built.views[3].captured);
    ASSERT_EQ(built.info.sources.size(), 2u);  // sources of the captured shapes are buildRig's (none here)
    EXPECT_EQ(built.info.sources[1], "template:tiny");
    EXPECT_NO_THROW(built.rig.validate("filled rig"));
    EXPECT_EQ(addTemplateShapes(t, built), 0);  // nothing left to add
}

namespace {

// A square grid of (n x n) vertices, `pitch` metres apart, centred at c and spanned by the
// unit axes a and b, wound so that its normals are a x b.
FaceMesh planeGrid(int n, double pitch, const Eigen::Vector3d& c, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    FaceMesh m;
    m.units = "m";
    m.vertices.resize(n * n, 3);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
            m.vertices.row(j * n + i) = (c + pitch * ((i - 0.5 * (n - 1)) * a + (j - 0.5 * (n - 1)) * b)).transpose();
    m.triangles.resize(2 * (n - 1) * (n - 1), 3);
    int t = 0;
    for (int j = 0; j + 1 < n; ++j)
        for (int i = 0; i + 1 < n; ++i) {
            const int v = j * n + i;
            m.triangles.row(t++) << v, v + 1, v + n + 1;
            m.triangles.row(t++) << v, v + n + 1, v + n;
        }
    return m;
}

// The mean distance the refinement moves a patch lying 2 mm in front of a plane scan whose
// normal is tilted `tiltDeg` from the camera's view ray, with the given view gate.
double refinedOffsetMm(double tiltDeg, double minViewCos, double fadeWeight = 0.5) {
    const double th = tiltDeg * M_PI / 180.0;
    const Eigen::Vector3d c(0, 0, 0.5), n(std::sin(th), 0, -std::cos(th));  // n faces the camera at the origin
    const Eigen::Vector3d a(std::cos(th), 0, std::sin(th)), b(0, -1, 0);     // a x b = n
    ScanTarget scan;
    scan.mesh = planeGrid(41, 0.002, c, a, b);
    scan.normals = computeVertexNormals(scan.mesh.vertices, scan.mesh.triangles);
    scan.boundary = boundaryVertices(scan.mesh.triangles, scan.mesh.numVertices());
    scan.closest = std::make_shared<MeshClosestPoint>(scan.mesh.vertices, scan.mesh.triangles);
    const FaceMesh patch = planeGrid(15, 0.002, c + 0.002 * n, a, b);
    EXPECT_GT(computeVertexNormals(patch.vertices, patch.triangles).row(0).dot(n), 0.99);  // the patch faces the camera
    NormalRefineOptions o;
    o.minViewCos = minViewCos;
    o.fadeWeight = fadeWeight;
    const Eigen::MatrixX3d moved = refineAlongNormals(patch.vertices, patch.triangles, scan, o);
    return 1000.0 * (moved - patch.vertices).rowwise().norm().mean();
}

}  // namespace

// The expression refinement's view gate (NormalRefineOptions::minViewCos; fitExpression's default
// 0.5): a scan seen at 70 deg from its normal (a fused scan's silhouette) gives no offsets
// under the gate, and the same patch goes onto it without the gate or with a looser one; a
// frontal scan is refined either way. NormalRefineOptions::fadeWeight scales the offsets.
TEST(NormalRefine, ViewGateKeepsGrazingVerticesOffTheScan) {
    EXPECT_NEAR(refinedOffsetMm(70, -1), 2.0, 0.1);   // no gate: onto the scan
    EXPECT_NEAR(refinedOffsetMm(70, 0.3), 2.0, 0.1);  // cos 70 deg = 0.34 passes a 0.3 gate
    EXPECT_LT(refinedOffsetMm(70, 0.5), 1e-9);        // but not 0.5: unmoved
    EXPECT_NEAR(refinedOffsetMm(0, 0.5), 2.0, 0.1);   // frontal: refined under the gate
    // fadeWeight scales the applied offset by min(1, w / fadeWeight), w the diffused data weight
    // (<= 1): a huge fadeWeight leaves the patch nearly where it was.
    EXPECT_LT(refinedOffsetMm(0, 0.5, 1e6), 1e-3);
    EXPECT_DOUBLE_EQ(ExpressionFitOptions{}.refinement.minViewCos, 0.5);
    EXPECT_DOUBLE_EQ(NeutralFitOptions{}.refinement.minViewCos, -1.0);
}
